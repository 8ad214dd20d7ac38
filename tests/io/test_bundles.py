"""One bundle protocol for the four models: the metadata schema (version 1), files written before it (version
0) read the same, the refusals, and loading a model without the trainer (optax, orbax)."""

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import jaxcontact as jc
from jaxcontact.io.bundles import FORMAT, VERSION, read_model, upgrade_metadata, write_model

MODELS = Path(jc.__file__).parent / "data" / "models"
KINDS = {"fdelta_bandai": "contact_net", "manifold_bandai": "manifold", "transfer_bandai": "transfer",
         "style_classifier_bandai": "style_classifier"}


def copy_bundle(name, folder):
    for suffix in (".msgpack", ".json"):
        shutil.copy(MODELS / f"{name}{suffix}", folder / f"{name}{suffix}")
    return folder / f"{name}.msgpack"


@pytest.mark.parametrize("name", list(KINDS))
def test_every_bundled_file_is_in_the_schema(name):
    meta = json.loads((MODELS / f"{name}.json").read_text())
    assert (meta["format"], meta["version"], meta["model"]) == (FORMAT, VERSION, KINDS[name])
    assert set(meta) == {"format", "version", "model", "model_config", "dtype", "arrays", "settings", "info"}
    assert all(np.all(np.isfinite(np.asarray(v))) for v in meta["arrays"].values())
    if KINDS[name] in ("manifold", "transfer"):  # the rules live in one key, and are InferenceRules
        assert jc.InferenceRules(**meta["settings"]["rules"]).to_dict() == meta["settings"]["rules"]


def test_the_bundled_rules_are_the_ones_the_models_run_by():
    from jaxcontact.pipeline import model_rules

    rules = json.loads((MODELS / "transfer_bandai.json").read_text())["settings"]["rules"]
    assert model_rules(jc.load_transfer()) == jc.InferenceRules(**rules)
    gain = json.loads((MODELS / "manifold_bandai.json").read_text())["settings"]["rules"]["drift_gain"]
    assert jc.load_manifold().rules.drift_gain == gain == 0.05 and rules["drift_gain"] == 0.1


def legacy_fdelta(v1: dict) -> dict:
    """The f_δ metadata layout written before the schema (``config``, ``hip_std`` and ``info`` at the top)."""
    return {"config": v1["model_config"], "hip_std": v1["arrays"]["hip_std"], "info": v1["info"]}


def legacy_manifold(v1: dict) -> dict:
    return {"model": "manifold", "model_config": v1["model_config"], "dtype": v1["dtype"], **v1["arrays"],
            **{k: v for k, v in v1["settings"].items() if k != "rules"}, "info": v1["info"],
            "drift_gain": v1["settings"]["rules"]["drift_gain"]}


def test_files_written_before_the_schema_load_the_same_and_upgrade(tmp_path):
    """Version 0: an f_δ file with ``config`` for its configuration and a manifold with its drift gain at the top
    read as the same models; upgrading rewrites the metadata only (the parameter bytes untouched)."""
    hip = np.linspace(-1, 3, 60, dtype=np.float32).reshape(20, 3)
    for name, legacy in (("fdelta_bandai", legacy_fdelta), ("manifold_bandai", legacy_manifold)):
        path = copy_bundle(name, tmp_path)
        v1 = json.loads(path.with_suffix(".json").read_text())
        path.with_suffix(".json").write_text(json.dumps(legacy(v1)))
        stored = read_model(path, KINDS[name])
        assert stored.version == 0 and stored.config == v1["model_config"]
        assert all(np.array_equal(stored.arrays[k], np.asarray(v, np.float32)) for k, v in v1["arrays"].items())
        before = path.read_bytes()
        assert upgrade_metadata(path) and not upgrade_metadata(path)
        assert path.read_bytes() == before
        again = json.loads(path.with_suffix(".json").read_text())
        if name == "fdelta_bandai":
            assert again == v1
            a, b = jc.load_fdelta(path), jc.load_fdelta()
            assert np.array_equal(np.asarray(jc.fdelta.logits(a, hip)), np.asarray(jc.fdelta.logits(b, hip)))
        else:
            assert again["settings"]["rules"] == jc.InferenceRules(drift_gain=0.05).to_dict()
            assert jc.load_manifold(path).rules.drift_gain == 0.05


def test_write_and_read_round_trip_and_refusals(tmp_path):
    f = jc.load_fdelta()
    path = tmp_path / "f.msgpack"
    f.save(path)
    text = path.with_suffix(".json").read_text()
    meta = json.loads(text)
    assert meta["arrays"]["hip_std"] == np.asarray(f.hip_std, np.float32).tolist() and meta["info"] == dict(f.info)
    back = jc.load_fdelta(path)
    import jax

    assert all(np.array_equal(np.asarray(a), np.asarray(b)) for a, b in
               zip(jax.tree_util.tree_leaves(back), jax.tree_util.tree_leaves(f)))
    assert (back.config, back.info) == (f.config, f.info)
    # a newer schema than this package reads: refused with both versions named
    path.with_suffix(".json").write_text(json.dumps({**meta, "version": VERSION + 1}))
    with pytest.raises(ValueError, match=rf"f.msgpack: metadata version {VERSION + 1} is newer than this package reads \({VERSION}\)"):
        jc.load_fdelta(path)
    path.with_suffix(".json").write_text(json.dumps({k: v for k, v in meta.items() if k != "arrays"}))
    with pytest.raises(ValueError, match=r"f.msgpack: its metadata has no 'arrays' object"):
        jc.load_fdelta(path)
    # a NaN statistic is refused before anything is written (strict JSON, nothing half-written)
    with pytest.raises(ValueError, match="Out of range float values are not JSON compliant"):
        write_model(tmp_path / "g.msgpack", "contact_net", f.params, config=f.config,
                    arrays={"hip_std": np.array([1.0, math.nan, 1.0])})
    assert not (tmp_path / "g.msgpack").exists() and not (tmp_path / "g.json").exists()
    with pytest.raises(ValueError, match=r"unknown model kind 'fdelta'"):
        write_model(tmp_path / "g.msgpack", "fdelta", f.params, config=f.config)
    with pytest.raises(FileNotFoundError, match=r"nothing.msgpack: no manifold here"):
        jc.load_manifold(tmp_path / "nothing.msgpack")


def test_bfloat16_parameters_round_trip(tmp_path):
    import jax

    m = jc.load_manifold()
    m.save(tmp_path / "m.msgpack", dtype="bfloat16")
    back = jc.load_manifold(tmp_path / "m.msgpack")
    assert json.loads((tmp_path / "m.json").read_text())["dtype"] == "bfloat16"
    for a, b in zip(jax.tree_util.tree_leaves(m.params), jax.tree_util.tree_leaves(back.params)):
        a, b = np.asarray(a), np.asarray(b)
        assert b.dtype == np.float32 and np.allclose(a, b, rtol=2 ** -8, atol=1e-30)  # bfloat16 keeps 8 bits


PROBE = """
import sys, json
import jaxcontact as jc
models = [jc.load_fdelta(), jc.load_manifold(), jc.load_transfer(), jc.load_style_classifier()]
walk = jc.load_bvh(sys.argv[1])
jc.project_motion(walk, speed=1.25)
print(json.dumps(sorted({m.split(".")[0] for m in sys.modules} & {"optax", "orbax"})))
"""


def test_loading_and_running_the_models_imports_no_trainer():
    walk = Path(jc.__file__).parent / "data" / "clips" / "dataset-1_walk_normal_001.bvh.gz"
    out = subprocess.run([sys.executable, "-c", PROBE, str(walk)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.splitlines()[-1]) == []


def test_info_describes_a_model_file(capsys):
    from jaxcontact.cli import main

    assert main(["info", str(MODELS / "transfer_bandai.msgpack"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert (d["kind"], d["version"], d["settings"]["manifold_file"]) == ("transfer", VERSION, "manifold_bandai.msgpack")
    assert d["settings"]["rules"]["contact_dial"] == "timing" and d["arrays"]["encoder_mean"] == [21, 12]
    assert main(["info", str(MODELS / "manifold_bandai.msgpack")]) == 0
    out = capsys.readouterr().out
    assert re.search(r"manifold \(manifold; metadata version 1, float32 parameters\)", out)
    assert "skeleton       21 joints" in out

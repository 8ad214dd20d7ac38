"""The command line starts light and reuses compilations: ``info`` and ``contacts`` import no Flax, Optax
or Orbax; the second run of a model command loads its programs from the persistent cache."""

import json
import os
import subprocess
import sys

from helpers import CLIPS

WALK = str(CLIPS / "dataset-1_walk_normal_001.bvh.gz")

PROBE = """
import collections, contextlib, io, json, sys
import jax
events = collections.Counter()
jax.monitoring.register_event_listener(lambda name, **kw: events.update([name]))
from jaxcontact.cli import main
out = io.StringIO()
with contextlib.redirect_stdout(out):
    rc = main(sys.argv[1:])
heavy = sorted({m.split(".")[0] for m in sys.modules} & {"flax", "optax", "orbax"})
print(json.dumps({"rc": rc, "heavy": heavy, "events": events, "stdout": out.getvalue()}))
"""


def probe(*args, env=None):
    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True,
                         env={**os.environ, **(env or {})})
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.splitlines()[-1])


def test_light_commands_import_no_flax_optax_orbax():
    r = probe("info", WALK)
    assert r["rc"] == 0 and r["heavy"] == [] and "Hips" in r["stdout"]
    r = probe("contacts", WALK, "--json")
    assert r["rc"] == 0 and r["heavy"] == [] and json.loads(r["stdout"])["fps"] == 30.0


def test_importtime_shows_no_flax_for_the_motion_commands():
    out = subprocess.run([sys.executable, "-X", "importtime", "-c", "import jaxcontact.cli.motion"],
                         capture_output=True, text=True, check=True)
    imported = {line.split("|")[-1].strip().split(".")[0] for line in out.stderr.splitlines() if "|" in line}
    assert "jaxcontact" in imported and not imported & {"flax", "optax", "orbax"}


def test_model_command_reuses_the_persistent_compilation_cache(tmp_path):
    env = {"JAXCONTACT_COMPILATION_CACHE": str(tmp_path / "xla")}
    first = probe("contacts", WALK, "--predict", "--json", env=env)
    assert first["events"].get("/jax/compilation_cache/cache_misses", 0) > 0
    assert any((tmp_path / "xla").iterdir())
    second = probe("contacts", WALK, "--predict", "--json", env=env)
    assert second["events"].get("/jax/compilation_cache/cache_misses", 0) == 0
    assert second["events"].get("/jax/compilation_cache/cache_hits", 0) > 0
    assert json.loads(first["stdout"]) == json.loads(second["stdout"])


def test_compilation_cache_folder_and_off_switch(monkeypatch, tmp_path):
    from jaxcontact.cli.compile_cache import (
        compilation_cache_dir,
        enable_compilation_cache,
    )

    monkeypatch.setenv("JAXCONTACT_COMPILATION_CACHE", str(tmp_path / "x"))
    assert compilation_cache_dir() == tmp_path / "x"
    for off in ("off", "0", "none", ""):
        monkeypatch.setenv("JAXCONTACT_COMPILATION_CACHE", off)
        assert compilation_cache_dir() is None and enable_compilation_cache() is None
    monkeypatch.delenv("JAXCONTACT_COMPILATION_CACHE")
    monkeypatch.setenv("JAXCONTACT_CACHE", str(tmp_path / "c"))
    assert compilation_cache_dir() == tmp_path / "c" / "compilation"
    from jaxcontact.core import exported

    # the contact edit's exported programs go with it
    import jax

    before = jax.config.jax_compilation_cache_dir  # the suite's own, put back
    try:
        assert enable_compilation_cache() == tmp_path / "c" / "compilation"
    finally:
        jax.config.update("jax_compilation_cache_dir", before)
    assert exported.kept_folder() == tmp_path / "c" / "compilation" / "exported"
    assert enable_compilation_cache(enabled=False) is None  # --no-compile-cache
    assert exported.kept_folder() is None


def test_parser_names_match_the_registries():
    from jaxcontact import cli, datasets, manifold, transfer
    from jaxcontact.core.profiles import PROFILES
    from jaxcontact.nn.manifold import VARIANTS

    assert cli.MANIFOLD_CONFIGS == tuple(sorted(manifold.CONFIGS))
    assert cli.TRANSFER_CONFIGS == tuple(sorted(transfer.CONFIGS))
    from jaxcontact import classifier

    assert cli.CLASSIFIER_CONFIGS == tuple(sorted(classifier.CONFIGS))
    assert cli.DATASET_NAMES == datasets.DATASETS
    assert cli.PROFILE_NAMES == tuple(sorted(PROFILES))
    assert cli.VARIANTS == VARIANTS
    import inspect

    from jaxcontact import control

    d = inspect.signature(control.edit_contacts).parameters
    assert (cli.EDIT_LAM, cli.EDIT_SIGMA, cli.EDIT_SMOOTHING, cli.EDIT_MAX_STEPS) == (
        d["lam"].default, d["sigma"].default, d["smoothing"].default, d["max_steps"].default)
    assert inspect.signature(control.edit_hip).parameters["max_steps"].default == cli.EDIT_MAX_STEPS
    assert cli.EDIT_STARTS == control.STARTS and d["start"].default == control.STARTS[0]
    from jaxcontact import pipeline

    assert cli.EDIT_OBJECTIVES == pipeline.OBJECTIVES
    from jaxcontact.control.feet import (FEET_FLOOR, FEET_FLOORS, FEET_PATH, FEET_PATHS, FEET_STANCE_LOSS, FEET_STANCE_LOSSES,
                                         FEET_FRAMES, FEET_FRAMES_CHOICES, FEET_SWING_LOSS, FEET_SWING_LOSSES)

    assert cli.EDIT_FEET_STANCES == FEET_STANCE_LOSSES and FEET_STANCE_LOSS == cli.EDIT_FEET_STANCES[0]
    assert cli.EDIT_FEET_PATHS == FEET_PATHS and FEET_PATH == cli.EDIT_FEET_PATHS[0]
    assert cli.EDIT_FEET_FLOORS == FEET_FLOORS and FEET_FLOOR == cli.EDIT_FEET_FLOORS[0]
    assert cli.EDIT_FEET_SWINGS == FEET_SWING_LOSSES and FEET_SWING_LOSS == cli.EDIT_FEET_SWINGS[0]
    assert cli.EDIT_FEET_FRAMES == FEET_FRAMES_CHOICES and FEET_FRAMES == cli.EDIT_FEET_FRAMES[0]
    from jaxcontact.control.feet import FEET_SETTINGS

    assert cli.EDIT_FEET_SETTINGS == FEET_SETTINGS
    assert inspect.signature(pipeline.edit_motion).parameters["feet_settings"].default == cli.EDIT_FEET_SETTINGS[0]
    assert inspect.signature(pipeline.edit_motion).parameters["objective"].default == cli.EDIT_OBJECTIVES[0]
    from jaxcontact.representation import footlock

    assert (cli.LOCK_HALF_LIFE, cli.LOCK_LEASH_CM) == (footlock.HALF_LIFE, footlock.RADIUS_CM)

"""The transfer command: output on the content's whole skeleton (the static joint_Root included), in its
world frame and length; bad weights, short clips and foreign skeletons refused with nothing written; export
of a generator beside its manifold and f_δ. A tiny, freshly initialised generator keeps it fast."""

import dataclasses
import json

import numpy as np
import pytest
from helpers import CLIPS, fresh_params

from jaxcontact import fdelta as FD
from jaxcontact import load_bvh, save_bvh
from jaxcontact import manifold as M
from jaxcontact.cli import main
from jaxcontact.representation.clip import encode_motion
from jaxcontact.transfer import CONFIGS, TransferModel
from jaxcontact.transfer.model import encoder_stats, param_template, skeleton_graph

WALK = CLIPS / "dataset-2_walk_normal_001.bvh.gz"


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory):
    m, f = M.load(), FD.load()
    clip = encode_motion(load_bvh(WALK), m.profile)
    cfg = dataclasses.replace(CONFIGS["tiny"].model, latent_tokens=m.latent_shape(64)[0], latent_width=m.latent_shape(64)[1])
    graph = skeleton_graph(m.skeleton, m.profile)
    mean, std = encoder_stats(clip.features[None, :256])
    model = TransferModel(cfg, fresh_params(param_template(cfg, graph, m.num_joints, 64), 2), mean, std, m, f, graph)
    path = tmp_path_factory.mktemp("model") / "tiny.msgpack"
    model.save(path)  # writes tiny.manifold.msgpack and tiny.fdelta.msgpack beside it
    return path


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    d = tmp_path_factory.mktemp("clips")
    m = load_bvh(WALK)
    cut = lambda a, b: m.replace(rotations=m.rotations[a:b], translations=m.translations[a:b])  # noqa: E731
    save_bvh(d / "content.bvh", cut(0, 100))
    save_bvh(d / "style.bvh", cut(120, 250))
    save_bvh(d / "short.bvh", cut(0, 40))
    return d


def test_transfer_writes_the_contents_whole_skeleton(tiny_model, clips, tmp_path, capsys):
    out = tmp_path / "o.bvh"
    rc = main(["transfer", "--content", str(clips / "content.bvh"), "--style", str(clips / "style.bvh"),
               "--checkpoint", str(tiny_model), "--style-weight", "0.5", "--json", "-o", str(out)])
    r = json.loads(capsys.readouterr().out)
    assert rc == 0 and r["frames"] == 100 and r["joints"] == 22 and 0 <= r["left_stance"] <= 1
    written, content = load_bvh(out), load_bvh(clips / "content.bvh")
    assert written.skeleton.names == content.skeleton.names and written.num_frames == 100
    assert abs(written.fps - 30.0) < 1e-3
    # the static joint_Root is written as the content has it, and the output starts where the content does
    np.testing.assert_allclose(written.translations[:, 0], content.translations[:, 0], atol=1e-4)
    gw, gc = written.global_positions(), content.global_positions()
    assert np.linalg.norm(gw[0, 1, [0, 2]] - gc[0, 1, [0, 2]]) < 1.0  # Hips on the floor plane, cm


def test_transfer_refuses_bad_input_and_writes_nothing(tiny_model, clips, tmp_path, capsys):
    out = tmp_path / "o.bvh"
    base = ["transfer", "--content", str(clips / "content.bvh"), "--checkpoint", str(tiny_model), "-o", str(out)]
    assert main(base + ["--style", str(clips / "style.bvh"), "--contact-weight", "-0.1"]) == 2
    assert "--contact-weight must be in [0, 1], got -0.1" in capsys.readouterr().err
    assert main(base + ["--style", str(clips / "short.bvh")]) == 1
    assert "short.bvh (style): 40 frames at 30 fps, fewer than the model's 64-frame window" in capsys.readouterr().err
    assert main(base + ["--style", str(CLIPS / "angry_13_000.bvh.gz")]) == 1
    err = capsys.readouterr().err
    assert "angry_13_000.bvh.gz" in err and "not a bandai skeleton" in err
    assert not out.exists()



def test_train_transfer_smoke_resume_and_init_from(tmp_path, monkeypatch, capsys):
    """Two steps of `train-transfer --config tiny`, resumed to three, then a continued run started from it
    (--init-from): it starts from the trained parameters, not a fresh initialisation, and records where it
    came from; the manifold and f_δ are untouched."""
    import jax

    from jaxcontact.transfer import load as load_transfer

    monkeypatch.setenv("JAXCONTACT_CACHE", str(tmp_path / "cache"))
    data = [str(CLIPS / "dataset-2_walk_normal_001.bvh.gz"), str(CLIPS / "dataset-2_walk_elderly_012.bvh.gz")]
    w, w2 = tmp_path / "w", tmp_path / "w2"
    base = ["train-transfer", "--data", *data, "--config", "tiny"]
    assert main([*base, "--workdir", str(w), "--steps", "2"]) == 0
    assert main([*base, "--workdir", str(w), "--steps", "3", "--resume"]) == 0
    logged = [json.loads(line) for line in (w / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in logged] == [1, 2, 3] and all(r["finite"] for r in logged)
    first = load_transfer(w)
    assert first.info["step"] == 3
    assert main([*base, "--workdir", str(w2), "--init-from", str(w), "--resume"]) == 2
    assert "not both" in capsys.readouterr().err
    assert main([*base, "--workdir", str(w2), "--init-from", str(w), "--steps", "1"]) == 0
    cont = load_transfer(w2)
    assert cont.info["step"] == 1
    # Adam's first step moves every parameter by the learning rate (1e-3: m̂/√v̂ = ±1, or 0 where the
    # gradient is 0) plus lr·wd·|p|; a fresh initialisation would be ~0.1 away
    a = np.concatenate([np.ravel(x) for x in jax.tree_util.tree_leaves(cont.params)])
    b = np.concatenate([np.ravel(x) for x in jax.tree_util.tree_leaves(first.params)])
    assert np.abs(a - b).max() <= 1e-3 * (1 + 1e-4 * np.abs(b).max()) * 1.001
    assert np.median(np.abs(a - b)) > 5e-4  # and it did take the step
    saved = json.loads((w2 / "config.json").read_text())
    assert saved["init_from"]["step"] == 3 and saved["init_from"]["workdir"] == str(w)
    assert saved["init_from_path"] == str(w)
    bundled = jax.tree_util.tree_leaves((M.load(), FD.load()))
    assert all(np.array_equal(x, y) for x, y in zip(jax.tree_util.tree_leaves((cont.manifold, cont.fdelta)), bundled))

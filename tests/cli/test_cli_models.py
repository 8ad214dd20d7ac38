"""The model commands: train, evaluate, sample, project and export, on tiny models and the bundled ones."""

import json

import numpy as np
from helpers import CLIPS


def test_cli_predict_and_eval_contact(tmp_path, monkeypatch, capsys):
    """contacts --predict prints the bundled f_δ's states; eval-contact prints the library's evaluation."""
    from jaxcontact import fdelta, load_bvh
    from jaxcontact.cli import main
    from jaxcontact.representation.clip import encode_motion

    monkeypatch.setenv("JAXCONTACT_CACHE", str(tmp_path))
    f, g = CLIPS / "dataset-1_walk_normal_001.bvh.gz", CLIPS / "dataset-2_walk_normal_001.bvh.gz"
    assert main(["contacts", str(f), "--predict", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    model, clip = fdelta.load(), encode_motion(load_bvh(f))
    states = np.asarray(fdelta.predict(model, clip.hip)).astype(int)
    assert d["left"] == states[:, 0].tolist() and d["right"] == states[:, 1].tolist() and len(d["left"]) == 195
    assert d["left"] != clip.contacts[:, 0].astype(int).tolist()  # predicted, not the labels
    assert main(["eval-contact", "--data", str(f), str(g), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    want = fdelta.evaluate_contact(model, [(c.hip, c.contacts) for c in (clip, encode_motion(load_bvh(g)))])
    assert r == {**want, "split": "all"}
    assert r["clips"] == 2 and r["precision"] > 0.8 and r["mode"] is None


def test_cli_train_eval_sample_project(tmp_path, monkeypatch, capsys):
    import json

    from jaxcontact import load_bvh
    from jaxcontact.cli import main

    monkeypatch.setenv("JAXCONTACT_CACHE", str(tmp_path / "cache"))
    clips = [str(CLIPS / "dataset-1_walk_normal_001.bvh.gz"), str(CLIPS / "dataset-2_walk_normal_001.bvh.gz")]
    w = str(tmp_path / "w")
    assert main(["train-manifold", "--data", *clips, "--config", "tiny", "--workdir", w, "--steps", "2",
                 "--lr-schedule", "cosine", "--final-lr-fraction", "0.1"]) == 0
    saved = json.loads((tmp_path / "w" / "config.json").read_text())["train"]
    assert (saved["lr_schedule"], saved["final_lr_fraction"], saved["steps"]) == ("cosine", 0.1, 2)
    capsys.readouterr()
    # a decayed run cannot silently change its schedule's end on resume
    assert main(["train-manifold", "--data", *clips, "--config", "tiny", "--workdir", w, "--steps", "3",
                 "--lr-schedule", "cosine", "--final-lr-fraction", "0.1", "--resume"]) == 1  # the checkpoint disagrees
    assert "decays its learning rate until step 2" in capsys.readouterr().err
    # --init-from: a new run starting from w's weights (stopped before its first step, so nothing compiles
    # again: they come back unchanged)
    import jaxcontact.manifold as JM
    from helpers import tree_allclose

    from jaxcontact.manifold import load as load_manifold

    w2 = str(tmp_path / "w2")
    real, made = JM.train_manifold, []
    monkeypatch.setattr(JM, "train_manifold", lambda *a, **kw: made.append(real(*a, **kw, stop_after=0)) or made[-1])
    assert main(["train-manifold", "--data", *clips, "--config", "tiny", "--workdir", w2, "--steps", "5",
                 "--init-from", w, "--learning-rate", "0.002", "--warmup-steps", "0"]) == 0
    monkeypatch.setattr(JM, "train_manifold", real)
    tree_allclose(made[0].params, load_manifold(w).params, atol=0)
    started = json.loads((tmp_path / "w2" / "config.json").read_text())
    assert started["init_from"]["path"] == w and started["init_from"]["step"] == 2 and started["train"]["learning_rate"] == 0.002
    capsys.readouterr()
    assert main(["train-manifold", "--data", *clips, "--config", "cpu", "--workdir", str(tmp_path / "w3"),
                 "--init-from", w]) == 2  # refused before the data are read
    assert "another network than this run's" in capsys.readouterr().err and not (tmp_path / "w3").exists()
    assert main(["train-manifold", "--data", *clips, "--config", "tiny", "--workdir", w2, "--init-from", w, "--resume"]) == 2
    assert "--init-from starts a new run" in capsys.readouterr().err
    assert main(["eval-manifold", "--checkpoint", w, "--data", *clips, "--samples", "2", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert {"contact_precision", "contact_recall", "fmd_vel", "foot_skating", "foot_skating_data",
            "reconstruction_cm"} <= set(r)
    assert (r["mode"], r["drift_gain"], r["samples"]) == ("velocity", 0.0, 2)  # what produced the numbers
    assert main(["eval-manifold", "--checkpoint", w, "--data", *clips, "--drift-gain", "1.5"]) == 2
    assert "--drift-gain must be in [0, 1]" in capsys.readouterr().err
    assert main(["sample", "--hip-from", clips[0], "-n", "2", "--out", str(tmp_path / "s"), "--checkpoint", w]) == 0
    files = sorted((tmp_path / "s").iterdir())
    assert len(files) == 2 and load_bvh(files[0]).num_frames == 195
    assert main(["project", clips[0], "-o", str(tmp_path / "p.bvh"), "--checkpoint", w]) == 0
    assert load_bvh(tmp_path / "p.bvh").num_frames == 195
    # the file is the library's projection, reconstructed in the input's world frame
    from jaxcontact import manifold
    from jaxcontact.representation.clip import decode_clip, encode_motion

    model, clip = manifold.load(w), encode_motion(load_bvh(clips[0]))
    feats = np.asarray(manifold.per_joint(model, manifold.project_clip(model, clip.features, clip.hip)))
    want = decode_clip(clip, encoded=clip.encoded._replace(features=feats)).global_positions()
    written = load_bvh(tmp_path / "p.bvh")
    assert written.skeleton.names == load_bvh(clips[0]).skeleton.names  # the input's whole skeleton, joint_Root too
    ix = [written.skeleton.names.index(n) for n in clip.motion.skeleton.names]
    assert np.abs(written.global_positions()[:, ix] - want).max() < 1e-3
    assert main(["project", clips[0], "-o", str(tmp_path / "p2.bvh"), "--checkpoint", w, "--drift-gain", "0.2"]) == 0
    a, b = load_bvh(tmp_path / "p.bvh"), load_bvh(tmp_path / "p2.bvh")
    assert np.abs(np.asarray(a.rotations) - np.asarray(b.rotations)).max() > 1e-6  # the gain reaches the file
    # export: the workdir's weights as a bundle with a model card; the card's numbers must be of the bundle's gain
    card = tmp_path / "card.json"
    card.write_text(json.dumps({"licence": "CC BY-NC 4.0", "held_out": {"drift_gain": 0.1, "contact_precision": 0.5}}))
    assert main(["export", "manifold", "--checkpoint", w, "--card", str(card), "--drift-gain", "0.2",
                 "-o", str(tmp_path / "bad.msgpack")]) == 2
    assert "measured with drift_gain 0.1; the file would carry 0.2 (--drift-gain)" in capsys.readouterr().err and not (tmp_path / "bad.msgpack").exists()
    assert main(["export", "manifold", "--checkpoint", w, "--card", str(card), "--drift-gain", "0.1",
                 "-o", str(tmp_path / "m.msgpack")]) == 0
    bundled, trained = load_manifold(tmp_path / "m.msgpack"), load_manifold(w)
    tree_allclose(bundled.params, trained.params)
    assert bundled.rules.drift_gain == 0.1 and bundled.info["licence"] == "CC BY-NC 4.0" and bundled.info["step"] == 2
    assert bundled.info["held_out"]["contact_precision"] == 0.5
    # (a skeleton the manifold was not trained on is retargeted: tests/core/test_skeleton_map.py)


def test_train_style_classifier_learns_the_fixture_styles_and_resumes(tmp_path, monkeypatch, capsys):
    """`train-style-classifier --config tiny` on the five dataset-2 fixture clips (four styles, the labels
    read from their JSON files): the labels are those four, sorted; the loss falls and each clip's windows
    are classified as its own style after 80 steps; the run records its data; ``--resume`` continues the
    step count where it stopped, and ``--resume`` of an empty workdir is refused."""
    from jaxcontact import datasets
    from jaxcontact.classifier import load
    from jaxcontact.classifier.model import clip_logits
    from jaxcontact.cli import main

    monkeypatch.setenv("JAXCONTACT_CACHE", str(tmp_path / "cache"))
    names = ["elderly_012", "exhausted_005", "feminine_001", "normal_001", "normal_017"]
    clips = [str(CLIPS / f"dataset-2_walk_{n}.bvh.gz") for n in names]
    w = tmp_path / "w"
    base = ["train-style-classifier", "--data", *clips, "--config", "tiny", "--workdir", str(w)]
    assert main([*base, "--steps", "60", "--checkpoint-every", "20"]) == 0
    assert sorted(int(d.name) for d in (w / "checkpoints").iterdir() if d.name.isdigit())[-1] == 60
    assert f"checkpoints and metrics in {w}" in capsys.readouterr().out
    assert main([*base, "--steps", "80", "--checkpoint-every", "20", "--resume"]) == 0
    logged = [json.loads(line) for line in (w / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in logged] == list(range(1, 81))
    assert np.mean([r["loss"] for r in logged[-10:]]) < 0.5 * np.mean([r["loss"] for r in logged[:10]])
    model = load(w)
    assert model.labels == ("elderly", "exhausted", "feminine", "normal") and model.info["step"] == 80
    saved = json.loads((w / "config.json").read_text())
    assert saved["data"] == clips and saved["config"] == "tiny" and saved["labels"] == list(model.labels)
    ds = datasets.build_dataset(clips, datasets.DatasetConfig())
    for c, n in enumerate(names):
        assert model.labels[int(np.argmax(clip_logits(model, ds.features[ds.clip_slice(c)])))] == n.split("_")[0]
    capsys.readouterr()
    assert main([*base[:-1], str(tmp_path / "empty"), "--resume"]) == 1
    assert "no checkpoint to resume from" in capsys.readouterr().err

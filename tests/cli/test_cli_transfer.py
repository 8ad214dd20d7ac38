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
               "--checkpoint", str(tiny_model), "--style-weight", "0.5", "--trajectory-weight", "0.5",
               "--contact-weight", "0.5", "--trajectory-dial", "path", "--contact-dial", "gait", "--json", "-o", str(out)])
    r = json.loads(capsys.readouterr().out)
    assert rc == 0 and r["frames"] == 100 and r["joints"] == 22 and 0 <= r["left_stance"] <= 1
    assert (r["trajectory_dial"], r["contact_dial"], r["trajectory_weight"]) == ("path", "gait", 0.5)
    assert r["drift_gain"] == M.load().rules.drift_gain  # the manifold's own unless --drift-gain says otherwise
    written, content = load_bvh(out), load_bvh(clips / "content.bvh")
    assert written.skeleton.names == content.skeleton.names and written.num_frames == 100
    assert abs(written.fps - 30.0) < 1e-3
    # the static joint_Root is written as the content has it, and the output starts where the content does
    np.testing.assert_allclose(written.translations[:, 0], content.translations[:, 0], atol=1e-4)
    gw, gc = written.global_positions(), content.global_positions()
    assert np.linalg.norm(gw[0, 1, [0, 2]] - gc[0, 1, [0, 2]]) < 1.0  # Hips on the floor plane, cm


def test_transfer_lock_feet_changes_only_the_legs_and_skates_less(tiny_model, clips, tmp_path, capsys):
    """``--lock-feet``: the written file differs from the plain output in the legs' rotations only (every
    other channel as written without it), and its feet move less over the ground."""
    from jaxcontact.core.profiles import get_profile
    from jaxcontact.metrics import foot_skating

    outs = {}
    for flag in ([], ["--lock-feet"]):
        out = tmp_path / f"o{len(flag)}.bvh"
        assert main(["transfer", "--content", str(clips / "content.bvh"), "--style", str(clips / "style.bvh"),
                     "--checkpoint", str(tiny_model), "--json", "-o", str(out)] + flag) == 0
        r = json.loads(capsys.readouterr().out)
        assert r["feet_locked"] is bool(flag) and r["trajectory_dial"] == r["contact_dial"] == "code"  # the file's own
        outs[bool(flag)] = load_bvh(out)
    plain, locked = outs[False], outs[True]
    names = plain.skeleton.names
    legs = [names.index(f"{b}_{s}") for s in "LR" for b in ("UpperLeg", "LowerLeg", "Foot")]
    rest = [j for j in range(len(names)) if j not in legs]
    np.testing.assert_array_equal(locked.rotations[:, rest], plain.rotations[:, rest])
    np.testing.assert_array_equal(locked.translations, plain.translations)
    assert np.abs(locked.rotations[:, legs] - plain.rotations[:, legs]).max() > 1e-3
    feet = list(get_profile("bandai").foot_indices(plain.skeleton))
    # the feet's mean ground speed, every frame counted (a fresh generator's feet need not touch the floor)
    speed = lambda m: foot_skating(m.global_positions()[:, feet], height_limit=1e6)  # noqa: E731
    assert speed(locked) < speed(plain), (speed(locked), speed(plain))


def _with_joint(m, name, parent, child=None, rotation=(1.0, 0.0, 0.0, 0.0)):
    """``m`` with a joint ``name`` under ``parent``, 8 cm along x, rotating by ``rotation`` (w, x, y, z before
    normalising) on every frame, appended after the last joint; with ``child``, it sits between ``parent`` and
    ``child`` instead, just before ``child`` in the joint order (``child`` re-parented to it, its offset kept, the
    new joint's offset zero)."""
    from jaxcontact.core.motion import Motion
    from jaxcontact.core.skeleton import Skeleton

    sk = m.skeleton
    J = len(sk.names)
    k = J if child is None else sk.names.index(child)  # where the new joint goes
    new = lambda i: i if i < 0 or i < k else i + 1  # noqa: E731  (old index → new)
    parents = [new(q) for q in sk.parents]
    parents.insert(k, new(sk.names.index(parent)))
    if child is not None:
        parents[k + 1] = k
    off = [8.0, 0.0, 0.0] if child is None else [0.0, 0.0, 0.0]
    offsets = np.insert(np.asarray(sk.offsets), k, off, axis=0)
    q = np.asarray(rotation, np.float64) / np.linalg.norm(rotation)
    rots = np.insert(np.asarray(m.rotations), k, q, axis=1)
    trans = np.insert(np.asarray(m.translations), k, off, axis=1)
    ends = tuple((new(j), o) for j, o in sk.end_sites)
    names = sk.names[:k] + (name,) + sk.names[k:]
    channels = m.channels[:k] + (("Zrotation", "Xrotation", "Yrotation"),) + m.channels[k:]
    return Motion(Skeleton(names, tuple(parents), offsets, ends), rots, trans, m.frame_time, channels)


def test_joints_the_model_lacks_below_its_own_are_carried_from_the_file(tiny_model, clips, tmp_path, capsys):
    """A content file with a joint the model lacks under the left hand (a finger): ``transfer`` and ``project``
    write it back with the file's own rotation, and every other channel as for the file without it; a joint
    inserted between two of the model's joints is refused, with nothing written."""
    content = load_bvh(clips / "content.bvh")
    save_bvh(tmp_path / "finger.bvh", _with_joint(content, "Finger_L", "Hand_L", rotation=(0.9, 0.3, 0.1, 0.0)))
    outs = {}
    for name in ("content", "finger"):
        src = clips / "content.bvh" if name == "content" else tmp_path / "finger.bvh"
        for cmd in ("transfer", "project"):
            out = tmp_path / f"{cmd}_{name}.bvh"
            args = (["transfer", "--content", str(src), "--style", str(clips / "style.bvh"), "--checkpoint", str(tiny_model)]
                    if cmd == "transfer" else ["project", str(src)])
            assert main(args + ["-o", str(out)]) == 0, capsys.readouterr().err
            outs[cmd, name] = load_bvh(out)
    written_file = load_bvh(tmp_path / "finger.bvh")
    for cmd in ("transfer", "project"):
        plain, finger = outs[cmd, "content"], outs[cmd, "finger"]
        assert finger.skeleton.names == written_file.skeleton.names  # the file's whole skeleton, joint_Root too
        assert plain.skeleton.names == content.skeleton.names
        f = finger.skeleton.names.index("Finger_L")
        np.testing.assert_allclose(np.abs((finger.rotations[:, f] * written_file.rotations[:, f]).sum(-1)), 1.0, atol=1e-6)
        rest = [finger.skeleton.names.index(n) for n in plain.skeleton.names]
        np.testing.assert_allclose(finger.rotations[:, rest], plain.rotations, atol=1e-5)
        np.testing.assert_allclose(finger.translations[:, rest], plain.translations, atol=1e-3)
    # the same joints, each joint's children in the reverse order (legs before the spine): refused, said so
    from jaxcontact.core.motion import Motion
    from jaxcontact.core.skeleton import Skeleton

    sk = content.skeleton
    order, stack = [], [sk.parents.index(-1)]
    while stack:  # depth first, children in reverse
        j = stack.pop()
        order.append(j)
        stack += [c for c in range(len(sk.names)) if sk.parents[c] == j]
    new = {old: i for i, old in enumerate(order)}
    swapped = Motion(Skeleton(tuple(sk.names[j] for j in order), tuple(-1 if sk.parents[j] < 0 else new[sk.parents[j]] for j in order),
                              np.asarray(sk.offsets)[order], tuple((new[j], o) for j, o in sk.end_sites)),
                     np.asarray(content.rotations)[:, order], np.asarray(content.translations)[:, order], content.frame_time,
                     tuple(content.channels[j] for j in order))
    save_bvh(tmp_path / "swapped.bvh", swapped)
    assert load_bvh(tmp_path / "swapped.bvh").skeleton.names != sk.names
    capsys.readouterr()
    # joints in another order, or one between the model's joints: not the model's skeleton as it is, so
    # retargeted onto the model and written back on the file's own rig (the extra joint keeping its motion)
    from jaxcontact.pipeline import _model_difference

    want = tuple(M.load().skeleton.names)  # the tiny model's manifold is the bundled one
    assert "another order" in _model_difference(swapped.skeleton, "Hips", want)[1]
    wrist = _with_joint(content, "Wrist_L", "LowerArm_L", child="Hand_L")
    save_bvh(tmp_path / "wrist.bvh", wrist)
    out = tmp_path / "w.bvh"
    assert main(["transfer", "--content", str(tmp_path / "wrist.bvh"), "--style", str(clips / "style.bvh"),
                 "--checkpoint", str(tiny_model), "-o", str(out)]) == 0, capsys.readouterr().err
    written = load_bvh(out)
    assert written.skeleton.names == wrist.skeleton.names
    assert "['Wrist_L'] lie between the model's joints" in _model_difference(wrist.skeleton, "Hips", want)[1]
    w = wrist.skeleton.index("Wrist_L")
    np.testing.assert_allclose(np.asarray(written.rotations)[:, w], np.asarray(wrist.rotations)[:written.num_frames, w], atol=1e-4)


def test_paper_rules_set_the_papers_gain_and_dials(tiny_model, clips, tmp_path, capsys):
    """``--paper-rules``: drift gain 0 and the code dials, whatever the file carries; refused beside a flag it
    sets, with nothing written."""
    out = tmp_path / "o.bvh"
    base = ["transfer", "--content", str(clips / "content.bvh"), "--style", str(clips / "style.bvh"),
            "--checkpoint", str(tiny_model), "--json", "-o", str(out)]
    for flag in (["--drift-gain", "0.1"], ["--contact-dial", "timing"], ["--trajectory-dial", "code"]):
        assert main(base + ["--paper-rules"] + flag) == 2
        assert f"--paper-rules sets {flag[0]} itself" in capsys.readouterr().err and not out.exists()
    assert main(base + ["--paper-rules", "--trajectory-weight", "0.5", "--contact-weight", "0.5"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert (r["drift_gain"], r["trajectory_dial"], r["contact_dial"]) == (0.0, "code", "code") and out.exists()
    assert M.load().rules.drift_gain > 0  # not the manifold's own gain
    # the same motion as the library's transfer_motion at InferenceRules.paper()
    from jaxcontact.pipeline import DialWeights, InferenceRules, transfer_motion
    from jaxcontact.transfer import load

    lib = transfer_motion(load_bvh(clips / "content.bvh"), load_bvh(clips / "style.bvh"), model=load(tiny_model),
                          weights=DialWeights(1.0, 0.5, 0.5), rules=InferenceRules.paper())
    np.testing.assert_allclose(load_bvh(out).global_positions(), lib.global_positions(), atol=1e-2)


def test_the_library_and_the_command_write_the_same_transfer(tiny_model, clips, tmp_path, capsys):
    """``transfer_motion`` on two loaded motions returns the motion ``jaxcontact transfer`` writes (global
    positions within 1e-2 cm, the file's 6 decimals), on the content's whole skeleton; the model's own rules
    (its file's drift gain and dials) are what it runs by."""
    from jaxcontact.pipeline import DialWeights, model_rules, transfer_motion
    from jaxcontact.transfer import load

    out = tmp_path / "o.bvh"
    assert main(["transfer", "--content", str(clips / "content.bvh"), "--style", str(clips / "style.bvh"),
                 "--checkpoint", str(tiny_model), "--style-weight", "0.7", "--contact-weight", "0.3",
                 "--trajectory-dial", "path", "--json", "-o", str(out)]) == 0
    r = json.loads(capsys.readouterr().out)
    model = load(tiny_model)
    rules = model_rules(model).replace(trajectory_dial="path")
    assert (r["drift_gain"], r["trajectory_dial"], r["contact_dial"]) == (rules.drift_gain, "path", rules.contact_dial)
    content = load_bvh(clips / "content.bvh")
    lib = transfer_motion(content, load_bvh(clips / "style.bvh"), model=model, rules=rules,
                          weights={"style": 0.7, "contact": 0.3})
    written = load_bvh(out)
    assert lib.skeleton.names == written.skeleton.names == content.skeleton.names
    gw, gl = written.global_positions(), lib.global_positions()
    np.testing.assert_allclose(gw, gl, atol=1e-2)
    # and a different rule gives a different motion (so the comparison can fail)
    other = transfer_motion(content, load_bvh(clips / "style.bvh"), model=model, rules=rules.replace(drift_gain=0.5),
                            weights=DialWeights(0.7, 0.3, 0.0))
    assert np.abs(other.global_positions() - gl).max() > 0.1
    with pytest.raises(ValueError, match="the style weight must be a finite number >= 0 and <= 1"):
        transfer_motion(content, content, model=model, weights=DialWeights(1.5))


def test_transfer_refuses_bad_input_and_writes_nothing(tiny_model, clips, tmp_path, capsys):
    out = tmp_path / "o.bvh"
    base = ["transfer", "--content", str(clips / "content.bvh"), "--checkpoint", str(tiny_model), "-o", str(out)]
    assert main(base + ["--style", str(clips / "style.bvh"), "--contact-weight", "-0.1"]) == 2
    assert "--contact-weight must be in [0, 1], got -0.1" in capsys.readouterr().err
    assert main(base + ["--style", str(clips / "style.bvh"), "--drift-gain", "1.5"]) == 2
    assert "--drift-gain must be in [0, 1], got 1.5" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(base + ["--style", str(clips / "style.bvh"), "--trajectory-dial", "hip"])
    assert "invalid choice: 'hip' (choose from 'code', 'path', 'anchored')" in capsys.readouterr().err
    assert main(base + ["--style", str(clips / "short.bvh")]) == 1
    assert "short.bvh (style): 40 frames at 30 fps, fewer than the model's 64-frame window" in capsys.readouterr().err
    assert main(base + ["--style", str(CLIPS / "angry_13_000.bvh.gz")]) == 1  # a CMU run, 35 frames at 30 fps
    err = capsys.readouterr().err
    assert "angry_13_000.bvh.gz (style): 35 frames at 30 fps, fewer than the model's 64-frame window" in err
    assert not out.exists()





def test_train_transfer_overfits_one_pair_and_continues_with_init_from(tmp_path, monkeypatch, capsys):
    """`train-transfer --config tiny` on two one-window clips of different styles (so every batch is the
    same pair, each way round) for 10 steps: the loss is the paper's weighted sum of its terms, G_ccc
    reproduces the content better than at the first step, the generator's parameters move and the manifold
    and f_δ stay the bundled ones bit for bit. Then a run started from it (``init_from``, stopped before its
    first step so nothing compiles again) holds exactly its parameters and records where they came from.
    The generator starts from ``fresh_params`` (the Flax initialisers' distributions), which saves compiling
    its Flax init (7 s, most of it the random draws); ``param_template`` still traces that init."""
    import shutil

    import jax

    from jaxcontact import datasets
    from jaxcontact.transfer import LossWeights
    from jaxcontact.transfer import load as load_transfer
    from jaxcontact.transfer import train_transfer
    from jaxcontact.transfer.model import param_template

    monkeypatch.setenv("JAXCONTACT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr("jaxcontact.transfer.train.init_params",
                        lambda cfg, graph, J, T, rng: fresh_params(param_template(cfg, graph, J, T), 3))
    data = tmp_path / "data"
    data.mkdir()
    for name in ("dataset-2_walk_normal_001", "dataset-2_walk_elderly_012"):  # one 64-frame window each
        m = load_bvh(CLIPS / f"{name}.bvh.gz")
        save_bvh(data / f"{name}.bvh", m.replace(rotations=m.rotations[:64], translations=m.translations[:64]))
        shutil.copy(CLIPS / f"{name}.json", data / f"{name}.json")
    w, w2 = tmp_path / "w", tmp_path / "w2"
    base = ["train-transfer", "--data", str(data), "--config", "tiny"]
    assert main([*base, "--workdir", str(w), "--steps", "10", "--learning-rate", "5e-3", "--warmup-steps", "1",
                 "--seed", "3", "--checkpoint-every", "5"]) == 0
    logged = [json.loads(line) for line in (w / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in logged] == list(range(1, 11)) and all(r["finite"] for r in logged)
    last = logged[-1]
    assert last["grad_norm"] > 0 and all(last[k] > 0 for k in ("rec", "cyc", "style", "tj", "ctt"))
    assert last["loss"] == pytest.approx(last["rec"] + 0.5 * (last["cyc"] + last["style"] + last["tj"] + last["ctt"]), rel=1e-6)
    assert last["rec_content"] < 0.8 * logged[0]["rec_content"]  # G_ccc's L1 against the content
    saved = json.loads((w / "config.json").read_text())
    assert (saved["train"]["learning_rate"], saved["train"]["warmup_steps"], saved["train"]["seed"]) == (5e-3, 1, 3)
    first, earlier = load_transfer(w), load_transfer(w, step=5)
    assert first.info["step"] == 10
    leaves = lambda m: jax.tree_util.tree_leaves(m.params)  # noqa: E731
    # the checkpoint holds the generator's parameters only, and nearly all of them moved in five steps
    template = param_template(first.config, first.graph, first.manifold.num_joints, first.window)
    assert jax.tree_util.tree_structure(first.params) == jax.tree_util.tree_structure(template)
    moved = [not np.array_equal(a, b) for a, b in zip(leaves(first), leaves(earlier))]
    assert sum(moved) > 0.9 * len(moved)
    bundled = jax.tree_util.tree_leaves((M.load(), FD.load()))
    assert all(np.array_equal(x, y) for x, y in zip(jax.tree_util.tree_leaves((first.manifold, first.fdelta)), bundled))
    assert main([*base, "--workdir", str(w2), "--init-from", str(w), "--resume"]) == 2
    assert "not both" in capsys.readouterr().err
    assert main([*base, "--workdir", str(w2), "--loss-weight", "styl=2"]) == 2
    assert "NAME one of cyc, style" in capsys.readouterr().err
    # a resumed run keeps its loss: other weights are refused before anything trains
    assert main([*base, "--workdir", str(w), "--steps", "10", "--learning-rate", "5e-3", "--warmup-steps", "1",
                 "--seed", "3", "--checkpoint-every", "5", "--resume", "--loss-weight", "style=2"]) == 2
    assert "a resumed run keeps its loss" in capsys.readouterr().err
    assert saved["weights"]["style"] == 0.5 and saved["weights"]["style_labels"] == []
    assert main([*base, "--workdir", str(w2), "--loss-weight", "style.=2"]) == 2
    assert "style.LABEL" in capsys.readouterr().err
    assert not w2.exists()

    # L_style weighted by the style motion's label (a departure): the weights each batch carries are the
    # partner's label's, the others 1; a label the pairs lack is refused; a run saved with label weights
    # (lists in its JSON) resumes with the same ones and refuses others
    from jaxcontact.cli.transfer import _loss_weights
    from jaxcontact.transfer.train import TrainingPairs, resumed_config

    lw = _loss_weights(LossWeights(), ["style=100", "style.normal=3", "style.elderly=2", "style.normal=4"])
    assert lw.style == 100.0 and lw.style_labels == (("elderly", 2.0), ("normal", 4.0))
    ds = datasets.build_dataset([data], datasets.DatasetConfig(window=first.window))
    pairs = TrainingPairs.build(ds, "train", None, 0, (("elderly", 2.5),))
    assert pairs.labels == ("elderly", "normal") and len(pairs.starts) == 2
    batch = pairs.batch(np.array([0, 1, 1]), first.manifold)
    content_label = [pairs.labels[pairs.style_of_clip[pairs.starts[i, 0]]] for i in (0, 1, 1)]
    assert batch["w_style"].tolist() == [1.0 if c == "elderly" else 2.5 for c in content_label]  # the partner's label
    assert "w_style" not in TrainingPairs.build(ds, "train", None, 0).batch(np.array([0]), first.manifold)
    with pytest.raises(ValueError, match=r"style labels \['active'\], which the training pairs do not have"):
        TrainingPairs.build(ds, "train", None, 0, (("active", 2.0),))
    # contents from every clip (a departure), styles from dataset 2's: a dataset-1 normal walk is a content
    # only, paired with the other label; the style windows (and so the encoder statistics) stay dataset 2's
    m1 = load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
    save_bvh(data / "dataset-1_walk_normal_001.bvh", m1.replace(rotations=m1.rotations[:64], translations=m1.translations[:64]))
    shutil.copy(CLIPS / "dataset-1_walk_normal_001.json", data / "dataset-1_walk_normal_001.json")
    ds3 = datasets.build_dataset([data], datasets.DatasetConfig(window=first.window))
    one = [c for c in range(ds3.num_clips) if ds3.sources[c].take.startswith("dataset-1")]
    paper_pairs = TrainingPairs.build(ds3, "train", "dataset-2", 0)
    wide = TrainingPairs.build(ds3, "train", "dataset-2", 0, contents_from=None)
    assert len(one) == 1 and one[0] not in paper_pairs.starts[:, 0] and len(paper_pairs.starts) == 2
    assert sorted(wide.starts[:, 0].tolist()) == sorted(paper_pairs.starts[:, 0].tolist() + one)
    np.testing.assert_array_equal(wide.style_starts, paper_pairs.starts)
    i = int(np.flatnonzero(wide.starts[:, 0] == one[0])[0])
    for seed in range(5):
        partner = dataclasses.replace(wide, seed=seed).style_partner(i)
        assert ds3.sources[partner[0]].take.startswith("dataset-2") and ds3.sources[partner[0]].style == "elderly"
    with pytest.raises(ValueError, match="no train clip's take starts with 'dataset-9'"):
        TrainingPairs.build(ds3, "train", "dataset-2", 0, contents_from="dataset-9")
    (data / "dataset-1_walk_normal_001.bvh").unlink()
    (data / "dataset-1_walk_normal_001.json").unlink()
    w5 = tmp_path / "w5"
    w5.mkdir()
    (w5 / "config.json").write_text(json.dumps({"model": "transfer", "weights": dataclasses.asdict(lw)}))
    assert json.loads((w5 / "config.json").read_text())["weights"]["style_labels"] == [["elderly", 2.0], ["normal", 4.0]]
    assert resumed_config(w5, lw)["model"] == "transfer"
    with pytest.raises(ValueError, match="a resumed run keeps its loss"):
        resumed_config(w5, dataclasses.replace(lw, style_labels=(("elderly", 2.0),)))

    cfg = CONFIGS["tiny"]

    with pytest.raises(ValueError, match="a resumed run keeps its loss"):  # the library refuses it too
        train_transfer(ds, first.manifold, first.fdelta, w, dataclasses.replace(cfg, weights=LossWeights(style=2.0)),
                       resume=True)
    # continued from the command line (stopped before its first step, so nothing compiles again): the
    # parameters are exactly the first run's, and where they came from is recorded once, as given
    import jaxcontact.transfer as T

    real, made = T.train_transfer, []
    monkeypatch.setattr(T, "train_transfer", lambda *a, **kw: made.append(real(*a, **kw, stop_after=0)) or made[-1])
    assert main([*base, "--workdir", str(w2), "--init-from", str(w)]) == 0
    monkeypatch.setattr(T, "train_transfer", real)
    assert all(np.array_equal(np.asarray(a), np.asarray(b)) for a, b in zip(leaves(made[0]), leaves(first)))
    saved2 = json.loads((w2 / "config.json").read_text())
    assert saved2["init_from"] == {"path": str(w), "step": 10, "hip_head_zeroed": False, "encoder_stats_max_diff": 0.0}
    assert [k for k in saved2 if "init" in k] == ["init_from"]
    # a residual head can start from the paper's, with the head at zero; the reverse is refused
    res_cfg = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, hip_residual=True))
    cont = train_transfer(ds, first.manifold, first.fdelta, tmp_path / "w3", res_cfg, init_from=first, stop_after=0)
    assert all(not np.asarray(x).any() for x in jax.tree_util.tree_leaves(cont.params["hip_head"]))
    assert np.array_equal(np.asarray(cont.params["z_head"]["kernel"]), np.asarray(first.params["z_head"]["kernel"]))
    with pytest.raises(ValueError, match="only the paper's hip head"):
        train_transfer(ds, first.manifold, first.fdelta, tmp_path / "w4", cfg, init_from=cont, stop_after=0)
    # export names a manifold file already beside the output when it holds the run's manifold, else refuses
    out = tmp_path / "out"
    out.mkdir()
    M.load().save(out / "m.msgpack")
    other = M.load()
    other = dataclasses.replace(other, params=jax.tree_util.tree_map(lambda a: np.asarray(a) * 1.0001, other.params))
    other.save(out / "other.msgpack")
    capsys.readouterr()
    assert main(["export", "transfer", "--checkpoint", str(w), "--manifold", str(out / "other.msgpack"),
                 "-o", str(out / "g.msgpack")]) == 1
    assert "not the manifold the generator was trained with" in capsys.readouterr().err
    assert not (out / "g.msgpack").exists()
    assert main(["export", "transfer", "--checkpoint", str(w), "--manifold", str(out / "m.msgpack"),
                 "-o", str(out / "g.msgpack")]) == 0
    assert json.loads((out / "g.json").read_text())["settings"]["manifold_file"] == "m.msgpack"
    assert not (out / "g.manifold.msgpack").exists()
    back = load_transfer(out / "g.msgpack")
    assert all(np.array_equal(np.asarray(a), np.asarray(b)) for a, b in zip(leaves(back), leaves(first)))
    assert back.rules.drift_gain == back.manifold.rules.drift_gain == M.load().rules.drift_gain == 0.05  # the manifold's own, recorded
    # a generator file carries the drift gain its outputs are reconstructed at, over its manifold file's
    assert main(["export", "transfer", "--checkpoint", str(w), "--manifold", str(out / "m.msgpack"),
                 "--drift-gain", "0.1", "-o", str(out / "g1.msgpack")]) == 0
    assert json.loads((out / "g1.json").read_text())["settings"]["rules"]["drift_gain"] == 0.1
    g1 = load_transfer(out / "g1.msgpack")
    assert g1.rules.drift_gain == g1.manifold.rules.drift_gain == 0.1 and M.load(out / "m.msgpack").rules.drift_gain == 0.05
    assert g1.with_rules(g1.rules.replace(drift_gain=0.0)).manifold.rules.drift_gain == 0.0
    assert load_transfer(out / "g1.msgpack", manifold=back.manifold).rules.drift_gain == 0.05  # a manifold handed in keeps its own
    (out / "card.json").write_text(json.dumps({"held_out": {"drift_gain": 0.05}}))
    capsys.readouterr()
    assert main(["export", "transfer", "--checkpoint", str(w), "--manifold", str(out / "m.msgpack"), "--drift-gain",
                 "0.1", "--card", str(out / "card.json"), "-o", str(out / "g2.msgpack")]) == 2
    assert "measured with drift_gain 0.05; the file would carry 0.1 (--drift-gain)" in capsys.readouterr().err and not (out / "g2.msgpack").exists()
    assert main(["export", "style-classifier", "--checkpoint", str(w), "--drift-gain", "0.1", "-o", str(out / "c.msgpack")]) == 2
    # and the trajectory dial its card's numbers were measured with (the paper's "code" unless the card says)
    (out / "card.json").write_text(json.dumps({"held_out": {"trajectory_dial": "path"}}))
    assert main(["export", "transfer", "--checkpoint", str(w), "--manifold", str(out / "m.msgpack"),
                 "--card", str(out / "card.json"), "-o", str(out / "g3.msgpack")]) == 2
    assert "measured with trajectory_dial path; the file would carry code (--trajectory-dial)" in capsys.readouterr().err
    (out / "card.json").write_text(json.dumps({"held_out": {"trajectory_dial": "path", "contact_dial": "gait"}}))
    assert main(["export", "transfer", "--checkpoint", str(w), "--manifold", str(out / "m.msgpack"), "--trajectory-dial",
                 "path", "--card", str(out / "card.json"), "-o", str(out / "g3.msgpack")]) == 2
    assert "measured with contact_dial gait; the file would carry code (--contact-dial)" in capsys.readouterr().err
    assert main(["export", "transfer", "--checkpoint", str(w), "--manifold", str(out / "m.msgpack"), "--trajectory-dial",
                 "path", "--contact-dial", "gait", "--card", str(out / "card.json"), "-o", str(out / "g3.msgpack")]) == 0
    g3 = load_transfer(out / "g3.msgpack")
    assert (g3.rules.trajectory_dial, g3.rules.contact_dial) == ("path", "gait") and back.rules.trajectory_dial == back.rules.contact_dial == "code"
    assert main(["export", "manifold", "--checkpoint", str(w), "--trajectory-dial", "path", "-o", str(out / "x.msgpack")]) == 2


def test_export_reads_the_loss_weights_of_each_run_in_an_init_from_chain(tmp_path):
    """The runs a generator was continued through, first run first, from their config.json files (the
    chain stops where a workdir is not here)."""
    from jaxcontact.cli.models import _loss_weight_stages

    def run(name, steps, style, origin=None):
        (tmp_path / name).mkdir()
        meta = {"model": "transfer", "train": {"steps": steps}, "weights": {"style": style},
                **({"init_from": {"path": str(tmp_path / origin), "step": 1}} if origin else {})}
        (tmp_path / name / "config.json").write_text(json.dumps(meta))

    run("a", 3000, 0.5)
    run("b", 400, 100.0, "a")
    run("c", 400, 300.0, "b")
    run("d", 200, 300.0, "gone")
    assert _loss_weight_stages(tmp_path / "c") == [{"steps": 3000, "weights": {"style": 0.5}},
                                                   {"steps": 400, "weights": {"style": 100.0}},
                                                   {"steps": 400, "weights": {"style": 300.0}}]
    assert _loss_weight_stages(tmp_path / "d") == [{"steps": 200, "weights": {"style": 300.0}}]


def test_realise_contacts_is_refused_beside_what_it_cannot_go_with(tmp_path, capsys):
    """``--realise-contacts`` needs ``--contact-weight 1`` and no ``--lock-feet``: exit 2 before anything loads."""
    from helpers import CLIPS

    base = ["transfer", "--content", str(CLIPS / "dataset-2_walk_normal_017.bvh.gz"), "--style",
            str(CLIPS / "dataset-2_walk_elderly_012.bvh.gz"), "--realise-contacts", "-o", str(tmp_path / "o.bvh")]
    assert main(base + ["--contact-weight", "0.5"]) == 2
    assert "needs --contact-weight 1, got 0.5" in capsys.readouterr().err
    assert main(base + ["--contact-weight", "1", "--lock-feet"]) == 2
    assert "--realise-contacts and --lock-feet" in capsys.readouterr().err
    assert not (tmp_path / "o.bvh").exists()


def test_detail_legs_without_content_detail_is_refused(tmp_path, capsys):
    """``--detail-legs`` shares out the content's detail: without ``--content-detail`` (the bundled rules add none)
    it would change nothing, so the command exits 2 saying so and writes nothing."""
    from helpers import CLIPS

    out = tmp_path / "o.bvh"
    base = ["transfer", "--content", str(CLIPS / "dataset-2_walk_normal_017.bvh.gz"), "--style",
            str(CLIPS / "dataset-2_walk_elderly_012.bvh.gz"), "-o", str(out)]
    assert main(base + ["--detail-legs", "none"]) == 2
    assert "--detail-legs none shares out the content's detail, and these rules add none" in capsys.readouterr().err
    assert not out.exists()

"""Contact labels, body-part graph, dataset adapters, split, statistics and cache."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import CLIPS, MOCAP, shared_files
from jaxcontact import load_bvh
from jaxcontact import contacts as ct
from jaxcontact import datasets as D
from jaxcontact.bodyparts import body_graph, main_children
from jaxcontact.clip import encode_motion
from jaxcontact.features import prepare
from jaxcontact.profiles import MOTION_PUZZLE_CMU_JOINTS, detect_profile, get_profile


def feet_track(heights, xs):
    """(F, 4, 3) positions of four foot joints: given heights and x coordinates (z = 0)."""
    F = len(xs)
    p = np.zeros((F, 4, 3))
    p[..., 0] = xs[:, None]
    p[..., 1] = heights
    return p


def test_contacts_by_hand():
    # left ankle/toe still for frames 0-4, then moving 2 cm per frame; right leg always moving
    F = 10
    x_left = np.concatenate([np.zeros(5), 2.0 * np.arange(1, 6)])
    p = feet_track(np.zeros((F, 4)), x_left)
    p[:, 2:, 0] = 3.0 * np.arange(F)[:, None]
    c = np.asarray(ct.foot_contacts(p, (0, 1, 2, 3)))
    # frame 4 → 5 moves 2 cm (4 cm² > 1), so frames 0..3 are in contact
    np.testing.assert_array_equal(c[:, 0], [1, 1, 1, 1, 0, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(c[:, 1], np.zeros(F))
    # an ankle held still 8 cm above its rest height is not in contact (frame 4 moves up: not either)
    h = np.zeros((F, 4))
    h[5:, 0] = 8.0
    h[:, 1] = 20.0 + np.arange(F)  # the toe keeps moving
    c = np.asarray(ct.foot_contacts(feet_track(h, np.zeros(F)), (0, 1, 2, 3)))
    np.testing.assert_array_equal(c[:, 0], [1, 1, 1, 1, 0, 0, 0, 0, 0, 0])
    # a still toe on the floor is enough for the leg, whatever the ankle does
    h = np.zeros((F, 4))
    h[:, 0] = 5.0 + 3.0 * np.arange(F)
    c = np.asarray(ct.foot_contacts(feet_track(h, np.zeros(F)), (0, 1, 2, 3)))
    assert c[:, 0].all()
    # the paper's literal thresholds: 0.02 cm² (≈ 0.14 cm per frame) and absolute 10 cm
    slow = feet_track(np.full((F, 4), 3.0), 0.1 * np.arange(F))
    assert np.asarray(ct.foot_contacts(slow, (0, 1, 2, 3), ct.PAPER_EPS_V, ct.PAPER_EPS_H, relative=False)).all()
    assert not np.asarray(ct.foot_contacts(slow, (0, 1, 2, 3), 0.005, ct.PAPER_EPS_H, relative=False)).any()


def test_feature_contacts_by_hand_and_on_a_clip():
    # features (F, 4, 12): only the height (index 1) and the velocity (3:6) matter
    F = 6
    f = np.zeros((F, 4, 12))
    f[:, 1:, 3] = 3.0  # toe and right leg slide 3 cm per frame (9 cm² > 1)
    f[3:, 0, 4] = 0.8  # the left ankle lifts 0.8 cm per frame from frame 3 (0.64 cm² < 1) ...
    f[:, 0, 1] = [0.0, 0.0, 0.0, 0.0, 4.0, 7.0]  # ... and is 7 cm above its rest height at frame 5
    c = np.asarray(ct.feature_contacts(f, (0, 1, 2, 3)))
    np.testing.assert_array_equal(c[:, 0], [1, 1, 1, 1, 1, 0])
    assert not c[:, 1].any()
    # on real data the representation gives the labels computed from the joint positions
    clip = encode_motion(load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz"))
    feet = tuple(clip.motion.skeleton.index(n) for n in clip.profile.foot_joints)
    fc = np.asarray(ct.feature_contacts(clip.encoded.features, feet))
    assert np.mean(fc == clip.contacts.astype(bool)) > 0.99


def test_contact_events():
    from jaxcontact.metrics import contact_events

    c = np.array([[0, 1], [1, 1], [1, 0], [0, 0], [1, 0]])
    assert sorted(contact_events(c)) == [(0, -1, 3), (0, 1, 1), (0, 1, 4), (1, -1, 2)]


def test_stance_fraction_on_shared_normal_walks(mocap):
    files = [f for f in shared_files("bandai-namco-*/**/*_walk_normal_*.bvh.gz")]
    files.append(MOCAP / "100style-excerpt" / "Neutral_FW.bvh")
    assert len(files) >= 20
    fractions = [encode_motion(load_bvh(f)).contacts.mean() for f in files]
    assert 0.45 <= np.mean(fractions) <= 0.60, np.mean(fractions)


def test_bundled_walk_contacts_alternate():
    clip = encode_motion(load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz"))
    from jaxcontact.metrics import contact_events

    ev = contact_events(clip.contacts)
    # 195 frames of steady walking: about six strides, so at least 5 touch-downs per leg
    assert all(sum(1 for leg, k, _ in ev if leg == side and k == 1) >= 5 for side in (0, 1))
    assert 0.4 < clip.contacts.mean() < 0.6


@pytest.mark.parametrize("name,profile,joints", [
    ("dataset-1_walk_normal_001.bvh.gz", "bandai", None),
    ("neutral_01_000.bvh.gz", "cmu", None),
    ("neutral_01_000.bvh.gz", "cmu", MOTION_PUZZLE_CMU_JOINTS),
    ("Neutral_FW_first300.bvh.gz", "100style", None),
])
def test_body_graph(name, profile, joints):
    m = load_bvh(CLIPS / name)
    prof = detect_profile(m.skeleton)
    assert prof.name == profile
    skel = prepare(m, prof, joints=joints).skeleton
    g = body_graph(skel, prof)
    assert len(g.mids) == 10 and len(g.part_mids) == 5
    assert set(g.joint_part) == {0, 1, 2, 3, 4}
    covered = set().union(*map(set, g.mids))
    assert covered == set(range(len(skel.names)))
    np.testing.assert_allclose(g.joint_to_mid().sum(0), 1)
    names = lambda js: [skel.names[j] for j in js]  # noqa: E731
    assert skel.names[g.chains[0][-1]] == prof.feet[0][1] and skel.names[g.chains[1][-1]] == prof.feet[1][1]
    assert prof.hands[0] in names(g.chains[3]) and prof.hands[1] in names(g.chains[4])
    assert names(g.chains[2])[-1] == prof.head
    mc = main_children(skel, g)
    assert skel.names[mc[0]] in ("Spine", "LowerBack", "Chest")
    if joints is not None:  # Motion Puzzle's published grouping of its 21-joint CMU skeleton
        assert names(g.mids[0]) == ["Hips", "LeftUpLeg", "LeftLeg"]
        assert names(g.mids[4]) == ["Hips", "Spine", "Spine1"]
        assert names(g.mids[5]) == ["Spine1", "Neck1", "Head"]
        assert names(g.mids[6]) == ["Spine1", "LeftArm", "LeftForeArm"]
        assert names(g.mids[9]) == ["RightForeArm", "RightHand", "RightHandIndex1"]
        assert len(skel.names) == 21


def test_motion_puzzle_subset_keeps_global_positions():
    m = load_bvh(CLIPS / "neutral_01_000.bvh.gz")
    prof = get_profile("cmu")
    full = prepare(m, prof)
    sub = prepare(m, prof, joints=MOTION_PUZZLE_CMU_JOINTS)
    cols = [full.skeleton.index(n) for n in sub.skeleton.names]
    np.testing.assert_allclose(sub.global_positions(), full.global_positions()[:, cols], atol=1e-3)


def test_unknown_skeleton_error():
    m = load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
    from jaxcontact import Skeleton

    renamed = Skeleton(tuple(n + "_x" for n in m.skeleton.names), m.skeleton.parents, m.skeleton.offsets)
    with pytest.raises(ValueError, match="unknown skeleton.*missing"):
        detect_profile(renamed, "clip.bvh")


# ------------------------------------------------------------------------ adapters and split

def test_adapters_parse_names(tmp_path):
    for name in ["dataset-1_walk-back_not-confident_002.bvh.gz", "Angry_FW.bvh", "Angry_TR2.bvh", "old_13_001.bvh", "readme.txt"]:
        (tmp_path / name).write_text("x")
    (tmp_path / "Frame_Cuts.csv").write_text(
        "STYLE_NAME,FW_START,FW_STOP,TR2_START,TR2_STOP\nAngry,10,500,N/A,N/A\n")
    b = D.bandai_sources(tmp_path)
    assert [(s.content, s.style, s.take) for s in b] == [("walk-back", "not-confident", "dataset-1_walk-back_not-confident_002")]
    s100 = D.style100_sources(tmp_path)
    assert [(s.style, s.content, s.start, s.stop) for s in s100] == [("Angry", "FW", 10, 500), ("Angry", "TR2", 0, None)]
    x = D.xia_sources(tmp_path)
    assert [(s.style, s.content, s.take) for s in x] == [("old", "run", "old_13_001")]
    assert len(D.discover([tmp_path])) == 4
    with pytest.raises(ValueError, match="no clips recognised"):
        D.discover([tmp_path / "readme.txt"])


def fake_sources(groups):
    out = []
    for (style, content), n in groups.items():
        for t in range(n):
            out.append(D.ClipSource(f"/x/{style}_{content}_{t}", "bandai", style, content, f"{style}_{content}_{t:03d}"))
    return out


def test_split_by_take_is_stratified_and_seeded():
    src = fake_sources({("a", "walk"): 20, ("b", "walk"): 10, ("a", "run"): 5, ("b", "run"): 5, ("c", "bow"): 1})
    t1 = D.split_by_take(src, 0.1, seed=3)
    assert t1.sum() == round(0.1 * len(src))
    per = {}
    for s, t in zip(src, t1):
        per.setdefault((s.style, s.content), []).append(t)
    assert sum(per[("a", "walk")]) == 2 and sum(per[("b", "walk")]) == 1
    assert all(sum(v) < len(v) for v in per.values())  # no group loses every take
    assert np.array_equal(t1, D.split_by_take(src, 0.1, seed=3))
    assert not np.array_equal(t1, D.split_by_take(src, 0.1, seed=4))


def test_validation_split_comes_from_training_takes_only():
    src = fake_sources({("a", "walk"): 20, ("b", "walk"): 10, ("a", "run"): 10, ("b", "run"): 10})
    C, F = len(src), 70
    test = D.split_by_take(src, 0.1, seed=0)
    cfg = D.DatasetConfig(window=64, stride=32)
    z = np.zeros
    ds = D.WindowDataset(features=z((C * F, 1, 12), np.float32), hip=z((C * F, 3), np.float32),
                         contacts=z((C * F, 2), np.uint8), root_pos=z((C * F, 3), np.float32),
                         root_yaw=z(C * F, np.float32), floor=z(C, np.float32), clip_start=np.arange(C + 1) * F,
                         windows=np.array([(c, 0) for c in range(C)]), test=test, sources=src, skeleton=None,
                         profile="bandai", config=cfg, stats=None, skipped=[])
    v = ds.with_validation(0.1, seed=1)
    assert np.array_equal(v.test == 1, test == 1)  # the test takes do not move
    val = set(v.clip_ids("val"))
    train_before = set(np.nonzero(test == 0)[0])
    assert val <= train_before and len(val) == round(0.1 * len(train_before))
    assert set(v.clip_ids("train")) == train_before - val
    assert set(v.windows[v.window_ids("val"), 0]) == val
    assert set(v.window_starts("train")[:, 0]).isdisjoint(val)
    assert ds.window_ids("val").size == 0 and ds.with_validation(0.0) is ds
    assert np.array_equal(v.test, ds.with_validation(0.1, seed=1).test)
    with pytest.raises(ValueError, match="already has a validation split"):
        v.with_validation(0.1)
    with pytest.raises(ValueError, match=r"\[0, 1\)"):
        ds.with_validation(1.0)
    with pytest.raises(ValueError, match="split must be one of"):
        ds.window_ids("valid")


def test_build_dataset_on_fixtures(tmp_path):
    src = D.discover([CLIPS / "dataset-1_walk_normal_001.bvh.gz", CLIPS / "dataset-2_walk_normal_001.bvh.gz"])
    assert [s.dataset for s in src] == ["bandai", "bandai"]
    cfg = D.DatasetConfig(window=32, stride=16, test_fraction=0.5)
    calls = []
    ds = D.build_dataset(sources=src, config=cfg, cache=tmp_path, progress=lambda *a: calls.append(a))
    assert calls and calls[-1][0] == "encode"
    assert ds.num_clips == 2 and ds.features.shape == (195 + 273, 21, 12)
    assert ds.test.sum() == 1  # both takes are (normal, walk): one of the two is held out
    b = ds.batch(ds.window_ids("train")[:3])
    assert b["features"].shape == (3, 32, 21, 12) and b["hip"].shape == (3, 32, 3) and b["contacts"].shape == (3, 32, 2)
    # windows agree with the per-clip encoding
    clip = encode_motion(load_bvh(src[1].path))
    c, s = ds.windows[ds.windows[:, 0] == 1][2]
    np.testing.assert_allclose(ds.batch([np.nonzero((ds.windows == (c, s)).all(1))[0][0]])["features"][0],
                               clip.encoded.features[s : s + 32], atol=1e-4)
    # every start of a whole window in the training clip: its length − 31, windows at any offset
    tr = int(np.nonzero(ds.test == 0)[0][0])
    n_frames = (195, 273)[tr]
    starts = ds.window_starts("train")
    assert starts.shape == (n_frames - 31, 2) and set(starts[:, 0]) == {tr}
    np.testing.assert_array_equal(starts[:, 1], np.arange(n_frames - 31))
    tr_clip = encode_motion(load_bvh(src[tr].path))
    np.testing.assert_allclose(ds.gather([[tr, 7]])["features"][0], tr_clip.encoded.features[7:39], atol=1e-4)
    with pytest.raises(ValueError, match="past the end"):
        ds.gather([[tr, n_frames - 31]])
    # statistics: std pooled within each 3-vector group, from the training frames
    f = np.asarray(ds.features[ds.clip_slice(int(np.nonzero(ds.test == 0)[0][0]))], np.float64)
    g = f.reshape(-1, 21, 4, 3)
    pooled = np.sqrt(((g - g.mean(0)) ** 2).mean(axis=(0, 3)))
    np.testing.assert_allclose(ds.stats.feature_std.reshape(21, 4, 3)[..., 0], np.maximum(pooled, 1e-4), rtol=1e-4)
    # cached: a second build reads the same arrays; a different config is a different entry
    again = D.build_dataset(sources=src, config=cfg, cache=tmp_path)
    np.testing.assert_array_equal(np.asarray(again.features), ds.features)
    D.build_dataset(sources=src, config=D.DatasetConfig(window=16, stride=16), cache=tmp_path)
    assert len(list((tmp_path / "datasets").iterdir())) == 2


def test_statistics_come_from_training_split_only(tmp_path):
    src = D.discover([CLIPS / "dataset-1_walk_normal_001.bvh.gz", CLIPS / "dataset-2_walk_normal_001.bvh.gz"])
    # relabel so that the two takes share a group and one is held out
    src = [D.ClipSource(s.path, s.dataset, "normal", "walk", s.take) for s in src]
    ds = D.build_dataset(sources=src, config=D.DatasetConfig(test_fraction=0.5), cache=False)
    assert ds.test.sum() == 1
    train = ds.clip_slice(int(np.nonzero(ds.test == 0)[0][0]))
    np.testing.assert_allclose(ds.stats.feature_mean, np.asarray(ds.features[train], np.float64).mean(0), atol=1e-4)
    assert set(ds.window_ids("train")).isdisjoint(ds.window_ids("test"))


def test_100style_frame_cuts_on_excerpt(mocap, tmp_path):
    src = D.discover([mocap / "100style-excerpt"])
    fw = next(s for s in src if s.content == "FW")
    assert (fw.start, fw.stop) == (327, 7445)  # the dataset's real Frame_Cuts.csv row
    ds = D.build_dataset(sources=[fw], cache=tmp_path)
    # the excerpt has 1200 frames at 60 fps: usable part 327..1199, every 2nd frame at 30 fps
    assert ds.features.shape[0] == len(range(327, 1200, 2))


def test_cli_contacts_and_reconstruct(tmp_path):
    f = CLIPS / "Neutral_FW_first300.bvh.gz"
    out = subprocess.run([sys.executable, "-m", "jaxcontact", "contacts", str(f), "--json", "--plot", str(tmp_path / "c.png")],
                         capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert set(d) == {"fps", "left", "right"} and d["fps"] == 30.0 and len(d["left"]) == 150
    assert set(d["left"]) <= {0, 1} and (tmp_path / "c.png").stat().st_size > 10000
    out = subprocess.run([sys.executable, "-m", "jaxcontact", "reconstruct", str(f), "--mode", "position", "-o",
                          str(tmp_path / "r.bvh")], capture_output=True, text=True, check=True)
    assert "mean" in out.stdout and load_bvh(tmp_path / "r.bvh").num_frames == 150


def test_bundled_fdelta_predicts_walk_contacts():
    from jaxcontact.contact_model import evaluate_contact, load_contact_model

    model = load_contact_model()  # the bundled default, trained on the Bandai training split
    assert model.info["profile"] == "bandai" and "CC BY-NC" in model.info["licence"]
    clip = encode_motion(load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"))
    res = evaluate_contact(model, [(clip.encoded.hip, clip.contacts)])
    assert res["events"] > 20 and res["precision"] > 0.8 and res["recall"] > 0.8
    # gradients of the contact probabilities with respect to the hip are finite (Eq. 6 relies on it)
    import jax
    import jax.numpy as jnp

    g = jax.grad(lambda h: jnp.sum(model.predict(h)))(jnp.asarray(clip.encoded.hip))
    assert np.all(np.isfinite(np.asarray(g))) and float(jnp.abs(g).max()) > 0


def test_cli_predict_and_eval_contact(tmp_path):
    f = CLIPS / "dataset-1_walk_normal_001.bvh.gz"
    out = subprocess.run([sys.executable, "-m", "jaxcontact", "contacts", str(f), "--predict", "--json"],
                         capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert set(d) == {"fps", "left", "right"} and len(d["left"]) == 195
    out = subprocess.run([sys.executable, "-m", "jaxcontact", "eval-contact", "--data", str(f),
                          str(CLIPS / "dataset-2_walk_normal_001.bvh.gz"), "--json"],
                         capture_output=True, text=True, check=True, env=dict(os.environ, JAXCONTACT_CACHE=str(tmp_path)))
    r = json.loads(out.stdout)
    assert {"precision", "recall", "scaled_precision", "scaled_recall", "clips", "events"} <= set(r)
    assert r["clips"] == 2 and r["precision"] > 0.8

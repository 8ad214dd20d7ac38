"""Contact labels, body-part graph, dataset adapters, split, statistics and cache."""

import numpy as np
import pytest
from helpers import CLIPS

from jaxcontact import datasets as D
from jaxcontact import load_bvh
from jaxcontact.representation.clip import encode_motion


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


def test_cache_is_invalidated_when_a_source_file_changes(tmp_path):
    import shutil

    from jaxcontact import load_bvh, save_bvh

    data = tmp_path / "data"
    data.mkdir()
    clip = data / "dataset-1_walk_normal_001.bvh.gz"
    shutil.copy(CLIPS / clip.name, clip)
    cache = tmp_path / "cache"
    cfg = D.DatasetConfig(window=32, stride=16)
    a = D.build_dataset([data], cfg, cache=cache)
    assert len(list((cache / "datasets").iterdir())) == 1
    again = D.build_dataset([data], cfg, cache=cache)  # from the cache: memory-mapped arrays
    assert isinstance(again.features, np.memmap) and np.array_equal(again.features, a.features)
    # rewrite the clip with its first 60 frames only: a new key, and the dataset follows the file
    m = load_bvh(clip)
    save_bvh(clip, m.replace(rotations=m.rotations[:60], translations=m.translations[:60]))
    b = D.build_dataset([data], cfg, cache=cache)
    assert len(list((cache / "datasets").iterdir())) == 2
    k = round(m.fps / 30)  # frames kept at 30 fps
    assert len(a.features) == len(m.rotations[::k]) and len(b.features) == len(m.rotations[:60:k])


def test_dataset_errors(tmp_path):
    import shutil

    with pytest.raises(FileNotFoundError, match="nowhere: no such file or folder"):
        D.discover([tmp_path / "nowhere"])
    with pytest.raises(ValueError, match="unknown dataset 'mixamo'"):
        D.discover([CLIPS], dataset="mixamo")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no clips recognised"):
        D.discover([tmp_path / "empty"])
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    for name in ("dataset-1_walk_normal_001.bvh.gz", "neutral_01_000.bvh.gz"):
        shutil.copy(CLIPS / name, mixed / name)
    with pytest.raises(ValueError, match=r"clips of several skeletons in one dataset: \['bandai', 'cmu'\]"):
        D.build_dataset([mixed], cache=False)
    with pytest.raises(ValueError, match="unknown joint subset 'hands'"):
        D.build_dataset([CLIPS / "dataset-1_walk_normal_001.bvh.gz"], D.DatasetConfig(joints="hands"), cache=False)


@pytest.mark.parametrize("field, value, says", [
    ("window", 0, "window must be a whole number of frames of at least 1, got 0"),  # was 9 windows of 0 frames
    ("stride", 0, "stride must be a whole number of frames of at least 1, got 0"),  # was range()'s error
    ("stride", 1.5, "stride must be a whole number of frames of at least 1, got 1.5"),
    ("test_fraction", 1.0, r"test_fraction must lie in \[0, 1\), got 1.0"),
    ("eps_v", 0.0, "eps_v and eps_h must be positive"),
])
def test_dataset_config_refuses_values_out_of_range(field, value, says):
    from jaxcontact.datasets import DatasetConfig

    with pytest.raises(ValueError, match=f"DatasetConfig.{says}"):
        DatasetConfig(**{field: value})

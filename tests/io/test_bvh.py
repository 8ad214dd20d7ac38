"""BVH reading and writing: numbers from the file text, round trips, and bad input."""

import gzip

import jax
import numpy as np
import pytest
from helpers import CLIPS, fixture_clips, sample_files, shared_files
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from jaxcontact import BvhError, Motion, Skeleton, load_bvh, parse_bvh, save_bvh
from jaxcontact.io.bvh import format_bvh

SMALL = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Yrotation Xrotation Zrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
  JOINT Leg
  {
    OFFSET 2 -1 0
    CHANNELS 3 Xrotation Yrotation Zrotation
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
1 2 3 0 0 0 90 0 0 0 0 0
-1.5 90.25 -3 30 -20 10 10 20 30 45 0 0
"""


def test_small_file_numbers():
    m = parse_bvh(SMALL, "small.bvh")
    assert m.skeleton.names == ("Hips", "Chest", "Leg")
    assert m.skeleton.parents == (-1, 0, 0)
    assert m.skeleton.end_sites == ((1, (0.0, 5.0, 0.0)),)
    assert m.channels[1] == ("Yrotation", "Xrotation", "Zrotation")
    assert m.num_frames == 2 and abs(m.frame_time - 0.0333333) < 1e-15
    np.testing.assert_array_equal(m.translations[:, 0], [[1, 2, 3], [-1.5, 90.25, -3]])
    np.testing.assert_array_equal(m.translations[:, 1], [[0, 10, 0], [0, 10, 0]])
    ref = Rotation.from_euler("ZXY", [30, -20, 10], degrees=True).as_quat(scalar_first=True)
    np.testing.assert_allclose(np.abs(np.dot(m.rotations[1, 0], ref)), 1, atol=1e-14)
    ref = Rotation.from_euler("YXZ", [10, 20, 30], degrees=True).as_quat(scalar_first=True)
    np.testing.assert_allclose(np.abs(np.dot(m.rotations[1, 1], ref)), 1, atol=1e-14)
    with jax.enable_x64(True):
        gp = m.global_positions()
    # frame 0: chest yawed 90° about Y: offset (0, 10, 0) stays; the root is at (1, 2, 3)
    np.testing.assert_allclose(gp[0], [[1, 2, 3], [1, 12, 3], [3, 1, 3]], atol=1e-12)
    # frame 1: the leg offset (2, -1, 0) rotated by the root's ZXY(30, -20, 10)
    R = Rotation.from_euler("ZXY", [30, -20, 10], degrees=True)
    np.testing.assert_allclose(gp[1, 2], np.array([-1.5, 90.25, -3]) + R.apply([2, -1, 0]), atol=1e-12)


def test_frames_keeps_the_file_numbers_of_the_frames_asked_for():
    """``Motion.frames`` on the two-frame file: the second frame alone carries that frame's printed root
    position and rotation; an empty range is refused."""
    m = parse_bvh(SMALL, "small.bvh")
    last = m.frames(1)
    assert last.num_frames == 1 and last.frame_time == m.frame_time and last.channels == m.channels
    np.testing.assert_array_equal(last.translations[0, 0], [-1.5, 90.25, -3])
    ref = Rotation.from_euler("ZXY", [30, -20, 10], degrees=True).as_quat(scalar_first=True)
    np.testing.assert_allclose(np.abs(np.dot(last.rotations[0, 0], ref)), 1, atol=1e-14)
    np.testing.assert_array_equal(m.frames(0, -1).translations[0, 0], [1, 2, 3])
    with pytest.raises(ValueError, match="leaves no frame"):
        m.frames(2)


def test_bundled_bandai_first_frame_matches_file_text():
    path = CLIPS / "dataset-1_walk_normal_001.bvh.gz"
    first = gzip.decompress(path.read_bytes()).decode().split("Frame Time:")[1].splitlines()[1].split()
    vals = np.array(first, dtype=float)
    m = load_bvh(path)
    hips = m.skeleton.index("Hips")
    np.testing.assert_array_equal(m.translations[0, hips], vals[6:9])  # Hips X/Y/Z position channels
    ref = Rotation.from_euler("ZXY", vals[9:12], degrees=True).as_quat(scalar_first=True)
    np.testing.assert_allclose(np.abs(np.dot(m.rotations[0, hips], ref)), 1, atol=1e-14)
    assert m.channels[0] == ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")


@pytest.mark.parametrize("path", fixture_clips(), ids=lambda p: p.name)
def test_bundled_clip_round_trip(path, tmp_path, x64):
    m = load_bvh(path)
    out = tmp_path / ("copy.bvh.gz" if path.name.endswith(".gz") else "copy.bvh")
    save_bvh(out, m)
    m2 = load_bvh(out)
    assert m2.channels == m.channels and m2.frame_time == m.frame_time
    assert m2.skeleton.names == m.skeleton.names and m2.skeleton.end_sites == m.skeleton.end_sites
    np.testing.assert_array_equal(m2.translations, m.translations)  # full precision
    assert np.abs(m2.global_positions() - m.global_positions()).max() < 1e-9


@pytest.mark.parametrize("dataset", ["bandai-namco-1", "bandai-namco-2", "xia-cmu", "100style-excerpt"])
def test_round_trip_of_a_sample_of_shared_clips(dataset, mocap, tmp_path, x64):
    """Twelve clips of each set (every clip: ``python experiments/check_all_clips.py``)."""
    files = sample_files(shared_files(f"{dataset}/**/*.bvh*"), 12)
    assert files
    worst = 0.0
    for f in files:
        m = load_bvh(f)
        out = tmp_path / "rt.bvh"
        save_bvh(out, m)
        m2 = load_bvh(out)
        assert m2.channels == m.channels and m2.num_frames == m.num_frames and m2.frame_time == m.frame_time
        err = np.abs(m2.global_positions() - m.global_positions()).max()
        assert err < 1e-5, (f, err)
        worst = max(worst, err)


def test_every_shared_file_loads_with_its_frame_count(mocap):
    files = shared_files()
    assert len(files) >= 1000
    for f in files[::25]:  # every file: experiments/check_all_clips.py; here the header facts of a sample
        text = gzip.decompress(f.read_bytes()).decode() if f.name.endswith(".gz") else f.read_text()
        frames = int(text.split("Frames:")[1].split()[0])
        m = load_bvh(f)
        assert m.num_frames == frames
        assert np.all(np.isfinite(m.rotations)) and np.all(np.isfinite(m.translations))


# ----------------------------------------------------------------------------- bad input

def replace_line(text, lineno, new):
    lines = text.split("\n")
    lines[lineno - 1] = new
    return "\n".join(lines)


BAD = {
    "missing MOTION": (SMALL.split("MOTION")[0], None, "MOTION"),
    "truncated header": (SMALL[: SMALL.index("JOINT Leg")], None, "end of file|MOTION"),
    "truncated frame": (SMALL[:-9], 25, "expected 12"),
    "too many values": (replace_line(SMALL, 24, "1 " * 13), 24, "13 values, expected 12"),
    "too few values": (replace_line(SMALL, 24, "1 " * 11), 24, "11 values, expected 12"),
    "non-numeric token": (replace_line(SMALL, 24, "1 2 3 0 0 abc 90 0 0 0 0 0"), 24, "expected a number, found 'abc'"),
    "nan value": (replace_line(SMALL, 24, "1 2 3 0 0 nan 90 0 0 0 0 0"), 24, "non-finite"),
    "inf value": (replace_line(SMALL, 24, "1 2 3 0 0 -inf 90 0 0 0 0 0"), 24, "non-finite"),
    "overflow": (replace_line(SMALL, 24, "1 2 3 0 0 1e999 90 0 0 0 0 0"), 24, "non-finite"),
    "nan offset": (replace_line(SMALL, 8, "    OFFSET 0 nan 0"), 8, "OFFSET y"),
    "missing close brace": (SMALL.replace("  }\n  JOINT Leg", "  JOINT Leg"), None, "MOTION before joint|brace"),
    "extra close brace": (SMALL.replace("}\nMOTION", "}\n}\nMOTION"), 21, "unbalanced"),
    "unknown channel": (replace_line(SMALL, 9, "    CHANNELS 3 Yrotation Xrotation Wrotation"), 9, "unknown channel name 'Wrotation'"),
    "channel count too high": (replace_line(SMALL, 9, "    CHANNELS 4 Yrotation Xrotation Zrotation"), 10, "declares 4 channels but lists 3"),
    "channel count too low": (replace_line(SMALL, 9, "    CHANNELS 2 Yrotation Xrotation Zrotation"), 9, "declares 2 channels but lists more"),
    "repeated channel": (replace_line(SMALL, 9, "    CHANNELS 3 Yrotation Xrotation Yrotation"), 9, "repeated"),
    "unsupported layout": (replace_line(SMALL, 9, "    CHANNELS 2 Yrotation Xrotation"), 9, "unsupported channel layout"),
    "duplicate joint": (SMALL.replace("JOINT Leg", "JOINT Chest"), 15, "duplicate joint name 'Chest' \\(first on line 6\\)"),
    "no ROOT": (SMALL.replace("ROOT Hips", "JOINT Hips"), 2, "expected 'ROOT'"),
    "two roots": (SMALL.replace("}\nMOTION", "}\nROOT X\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nMOTION"), 21, "more than one ROOT"),
    "frames too many": (SMALL.replace("Frames: 2", "Frames: 3"), None, "'Frames: 3' \\(line 22\\) but the file has 2"),
    "frames too few": (SMALL.replace("Frames: 2", "Frames: 1"), 25, "more frame lines than 'Frames: 1'"),
    "frames not a number": (SMALL.replace("Frames: 2", "Frames: two"), 22, "frame count"),
    "zero frame time": (SMALL.replace("0.0333333", "0"), 23, "positive frame time"),
    "negative frame time": (SMALL.replace("0.0333333", "-0.03"), 23, "positive frame time"),
    "text frame time": (SMALL.replace("0.0333333", "fast"), 23, "positive frame time"),
    "no HIERARCHY": ("hello world\n", 1, "HIERARCHY"),
    "empty": ("", 1, "empty file"),
    "whitespace only": ("  \n\n ", 1, "empty file"),
    "missing OFFSET": (replace_line(SMALL, 8, ""), 14, "has no OFFSET"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_raises_bvherror_with_line(case, tmp_path):
    text, line, pattern = BAD[case]
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(BvhError, match=pattern) as info:
        load_bvh(path)
    msg = str(info.value)
    assert str(path) in msg
    assert isinstance(info.value, ValueError)
    if line is not None:
        assert f"line {line}:" in msg, msg
        assert info.value.line == line


def test_binary_and_bad_gzip(tmp_path):
    p = tmp_path / "bin.bvh"
    p.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(BvhError, match="binary|UTF-8"):
        load_bvh(p)
    p = tmp_path / "cut.bvh.gz"
    p.write_bytes(gzip.compress(SMALL.encode())[:40])
    with pytest.raises(BvhError, match="gzip"):
        load_bvh(p)
    p = tmp_path / "latin.bvh"
    p.write_bytes(SMALL.replace("Chest", "Ch\xe9st").encode("latin-1"))
    with pytest.raises(BvhError, match="line 6: invalid UTF-8"):
        load_bvh(p)
    with pytest.raises(BvhError, match="cannot read"):
        load_bvh(tmp_path / "missing.bvh")


def test_gzip_is_read_transparently(tmp_path):
    p = tmp_path / "small.bvh.gz"
    p.write_bytes(gzip.compress(SMALL.encode()))
    np.testing.assert_array_equal(load_bvh(p).translations, parse_bvh(SMALL).translations)


def test_save_is_atomic(tmp_path):
    m = parse_bvh(SMALL)
    target = tmp_path / "out.bvh"
    save_bvh(target, m)
    before = target.read_bytes()
    # a motion that cannot be written losslessly: the chest gets a translation but has no position channels
    bad = m.replace(translations=m.translations + 1.0)
    with pytest.raises(ValueError, match="Chest.*no position channels"):
        save_bvh(target, bad)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bvh"]


def test_save_failure_midway_leaves_nothing(tmp_path, monkeypatch):
    m = parse_bvh(SMALL)
    import jaxcontact.io.storage as storage

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(storage.os, "fsync", boom)
    with pytest.raises(OSError, match="disk full"):
        save_bvh(tmp_path / "x.bvh", m)
    assert list(tmp_path.iterdir()) == []


@st.composite
def random_motions(draw):
    J = draw(st.integers(1, 6))
    parents = [-1] + [draw(st.integers(0, j - 1)) for j in range(1, J)]
    orders = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
    chans = []
    for j in range(J):
        rc = tuple(f"{a}rotation" for a in draw(st.sampled_from(orders)))
        pos = draw(st.booleans()) or j == 0
        pc = ("Xposition", "Yposition", "Zposition") if pos else ()
        chans.append(pc + rc if draw(st.booleans()) else rc + pc)
    F = draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    e = rng.uniform(-180, 180, size=(F, J, 3))
    return J, tuple(parents), tuple(chans), e, rng


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
# derandomize: the same 30 examples on every run, so a failure reproduces; the seed of each motion is in the data
@given(random_motions())
def test_write_read_random_layouts(spec):
    J, parents, chans, e, rng = spec
    offsets = rng.normal(size=(J, 3)) * 10
    skel = Skeleton(tuple(f"j{k}" for k in range(J)), parents, offsets, ((J - 1, (0.0, 1.0, 0.0)),))
    F = e.shape[0]
    q = Rotation.from_euler("XYZ", e.reshape(-1, 3), degrees=True).as_quat(scalar_first=True).reshape(F, J, 4)
    t = np.broadcast_to(offsets, (F, J, 3)).copy()
    for j, c in enumerate(chans):
        if "Xposition" in c:
            t[:, j] = rng.normal(size=(F, 3)) * 50
    m = Motion(skel, q, t, 1 / 30, chans)
    m2 = parse_bvh(format_bvh(m))
    # the file lists joints depth first, which may reorder them: compare by name
    idx = [m2.skeleton.index(n) for n in skel.names]
    assert tuple(m2.channels[i] for i in idx) == chans
    assert [m2.skeleton.names[m2.skeleton.parents[i]] if m2.skeleton.parents[i] >= 0 else None for i in idx] == [
        skel.names[p] if p >= 0 else None for p in parents]
    np.testing.assert_array_equal(m2.translations[:, idx], t)
    with jax.enable_x64(True):
        np.testing.assert_allclose(m2.global_positions()[:, idx], m.global_positions(), atol=1e-9)
    d = np.abs(np.sum(m2.rotations[:, idx] * q, axis=-1))
    np.testing.assert_allclose(d, 1, atol=1e-12)


def test_motion_shape_errors_and_channel_rules(tmp_path):
    from jaxcontact import default_channels

    skel = Skeleton(("hips", "a", "b"), (-1, 0, 1), np.array([[0, 0, 0], [0, 1, 0], [0, 1, 0]], float))
    assert default_channels(skel) == (("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation"),
                                      ("Zrotation", "Yrotation", "Xrotation"), ("Zrotation", "Yrotation", "Xrotation"))
    assert default_channels(skel, "XZY")[1] == ("Xrotation", "Zrotation", "Yrotation")
    q = np.zeros((4, 3, 4))
    q[..., 0] = 1.0
    t = np.broadcast_to(np.asarray(skel.offsets), (4, 3, 3)).copy()
    with pytest.raises(ValueError, match=r"Motion.rotations must have shape \(F, 3, 4\), got \(4, 2, 4\)"):
        Motion(skel, q[:, :2], t, 1 / 30, default_channels(skel))
    with pytest.raises(ValueError, match=r"Motion.translations must have shape \(F, 3, 3\), got \(4, 3, 4\)"):
        Motion(skel, q, q, 1 / 30, default_channels(skel))
    with pytest.raises(ValueError, match="2 entries for 3 joints"):
        Motion(skel, q, t, 1 / 30, default_channels(skel)[:2])
    # a joint without rotation channels that rotates cannot be written without losing data
    chans = default_channels(skel)[:2] + ((),)
    turned = q.copy()
    turned[:, 2] = [np.cos(0.2), 0, np.sin(0.2), 0]
    with pytest.raises(ValueError, match="joint 'b' has no rotation channels but rotates"):
        save_bvh(tmp_path / "x.bvh", Motion(skel, turned, t, 1 / 30, chans))
    assert not (tmp_path / "x.bvh").exists()
    save_bvh(tmp_path / "y.bvh", Motion(skel, q, t, 1 / 30, chans))  # still: fine
    assert load_bvh(tmp_path / "y.bvh").channels[2] == ()
    # a non-finite value is refused where it is (load_bvh refuses such a file, so it must not be written)
    nan_q, inf_t = q.copy(), t.copy()
    nan_q[2, 1, 3] = np.nan
    inf_t[3, 0, 0] = np.inf
    with pytest.raises(ValueError, match=r"the rotation of joint 'a' at frame 2 is not finite .*1 joint-frames in all"):
        save_bvh(tmp_path / "n.bvh", Motion(skel, nan_q, t, 1 / 30, default_channels(skel)))
    with pytest.raises(ValueError, match=r"the translation of joint 'hips' at frame 3 is not finite"):
        save_bvh(tmp_path / "n.bvh", Motion(skel, q, inf_t, 1 / 30, default_channels(skel)))
    assert not (tmp_path / "n.bvh").exists()

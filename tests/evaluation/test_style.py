"""The visible-style measure on hand-made clips with answers worked by hand."""

import numpy as np
import pytest

from jaxcontact.evaluation import style as vs


def clip(positions):
    """Features (F, J, 12) whose positions are ``positions`` (F, J, 3); the other channels are noise the
    measure must ignore."""
    p = np.asarray(positions, float)
    f = np.random.default_rng(0).normal(size=p.shape[:2] + (12,))
    f[..., :3] = p
    return f


def test_descriptor_by_hand():
    # one joint at (0, 100, 0), (0, 100, 3), (0, 104, 3): mean (0, 101.33, 2), std per axis, speed (3 + 4)/2 cm a frame
    d = vs.descriptor(clip([[[0, 100, 0]], [[0, 100, 3]], [[0, 104, 3]]]))
    np.testing.assert_allclose(d[:3], [0, 304 / 3, 2])
    np.testing.assert_allclose(d[3:6], [0, np.std([100, 100, 104]), np.std([0, 3, 3])])
    np.testing.assert_allclose(d[6], 3.5 * 30)


def test_fit_axes_and_shift_by_hand():
    # normal takes at 0 and 2 (mean 1), elderly at 5 and 9 (mean 7): pooled sd sqrt((1 + 1 + 4 + 4) / 2)
    axes = vs.fit_axes({"normal": [[0.0], [2.0]], "elderly": [[5.0], [9.0]]})
    np.testing.assert_allclose(axes.scale, [np.sqrt(5)])
    assert axes.labels == ("elderly",) and axes.counts == {"normal": 2, "elderly": 2}
    assert vs.shift(axes, "elderly", [7.0], [1.0]) == pytest.approx(1.0)  # the whole way from normal to elderly
    assert vs.shift(axes, "elderly", [4.0], [1.0]) == pytest.approx(0.5)
    assert vs.shift(axes, "elderly", [1.0], [1.0]) == 0.0
    assert vs.shift(axes, "elderly", [-2.0], [1.0]) == pytest.approx(-0.5)  # away from the style
    with pytest.raises(KeyError, match="no style direction"):
        vs.shift(axes, "normal", [1.0], [1.0])


def test_shift_weighs_entries_by_their_spread_within_a_style():
    # entry 0 moves 6 between the styles with within-style sd 1; entry 1 moves 6 with sd 10: an output that
    # moved entry 0 the whole way and entry 1 not at all is (36 / 1) / (36 / 1 + 36 / 100) of the way
    axes = vs.fit_axes({"normal": [[-1, -10], [1, 10]], "x": [[5, -4], [7, 16]]})
    np.testing.assert_allclose(axes.scale, [np.sqrt(2), np.sqrt(200)])
    got = vs.shift(axes, "x", [6, 0], [0, 0])
    assert got == pytest.approx((36 / 2) / (36 / 2 + 36 / 200))


def test_distances_by_hand():
    a = clip([[[0, 0, 0], [0, 10, 0]], [[0, 0, 2], [0, 10, 2]]])
    b = clip([[[3, 0, 1], [0, 14, 1]], [[3, 0, 1], [0, 14, 1]], [[3, 0, 1], [0, 14, 1]]])
    assert vs.posture_distance(a, b) == pytest.approx((3 + 4) / 2)  # mean poses (0,0,1),(0,10,1) vs (3,0,1),(0,14,1)
    c = clip([[[0, 0, 0], [0, 10, 0]], [[0, 0, 0], [0, 10, 0]]])
    assert vs.frame_distance(a, c) == pytest.approx(1.0)  # 0 in frame 0, 2 in frame 1, both joints
    with pytest.raises(ValueError, match="one shape"):
        vs.frame_distance(a, b)
    with pytest.raises(ValueError, match="two frames"):
        vs.descriptor(a[:1])


def test_reach_and_joint_distances_by_hand():
    # a foot standing at (0, 0, 0) for 4 frames, kicked to (0, 30, 40) in one: median (0, 0, 0), reach 50 cm
    kick = clip([[[0, 0, 0], [0, 90, 0]]] * 4 + [[[0, 30, 40], [0, 90, 0]]])
    assert vs.reach(kick, 0) == pytest.approx(50.0) and vs.reach(kick, 1) == 0.0
    calm = clip([[[0, 0, 0], [0, 90, 0]]] * 4 + [[[0, 3, 4], [0, 90, 0]]])
    np.testing.assert_allclose(vs.joint_distances(kick, calm, [0, 1]), [(50 - 5) / 5, 0.0])
    with pytest.raises(ValueError, match="one shape"):
        vs.joint_distances(kick, calm[:3], [0])


def test_saved_axes_round_trip_and_the_bundled_ones_read_real_takes(tmp_path):
    """``save_axes``/``load_axes`` keep every number; the bundled directions (fitted on training and validation
    takes) read a held-out elderly take against a held-out normal one as most of the way to elderly, and two
    normal takes as close to nothing."""
    axes = vs.fit_axes({"normal": [[0.0, 1.0], [2.0, 3.0]], "x": [[5.0, 1.0], [9.0, 2.0]]})
    vs.save_axes(axes, tmp_path / "a.json", note="test")
    back = vs.load_axes(tmp_path / "a.json")
    assert back.labels == axes.labels and back.counts == axes.counts
    np.testing.assert_array_equal(back.scale, axes.scale)
    assert vs.shift(back, "x", [4.0, 2.0], [1.0, 2.0]) == vs.shift(axes, "x", [4.0, 2.0], [1.0, 2.0])
    import jaxcontact as jc
    from helpers import CLIPS

    bundled = vs.load_axes()
    assert set(bundled.labels) == {"active", "elderly", "exhausted", "feminine", "masculine", "youthful"}
    d = {n: vs.descriptor(jc.encode_motion(jc.load_bvh(CLIPS / f"dataset-2_walk_{n}.bvh.gz")).features)
         for n in ("normal_017", "normal_001", "elderly_012")}
    assert 0.7 < vs.shift(bundled, "elderly", d["elderly_012"], d["normal_017"]) < 1.3
    assert abs(vs.shift(bundled, "elderly", d["normal_001"], d["normal_017"])) < 0.3

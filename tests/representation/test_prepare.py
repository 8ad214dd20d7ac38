"""Contact labels, body-part graph, dataset adapters, split, statistics and cache. / Representation, hip integration and reconstruction, against the independent reference FK."""

import numpy as np
from helpers import CLIPS

from jaxcontact import Motion, Skeleton, load_bvh
from jaxcontact import rotations as rot
from jaxcontact.core.profiles import MOTION_PUZZLE_CMU_JOINTS, get_profile
from jaxcontact.representation.prepare import prepare, resample


def test_motion_puzzle_subset_keeps_global_positions():
    m = load_bvh(CLIPS / "neutral_01_000.bvh.gz")
    prof = get_profile("cmu")
    full = prepare(m, prof)
    sub = prepare(m, prof, joints=MOTION_PUZZLE_CMU_JOINTS)
    cols = [full.skeleton.index(n) for n in sub.skeleton.names]
    np.testing.assert_allclose(sub.global_positions(), full.global_positions()[:, cols], atol=1e-3)


def test_resample_rates():
    m = load_bvh(CLIPS / "Neutral_FW_first300.bvh.gz")  # 60 fps
    r = resample(m, 30)
    assert r.num_frames == 150 and abs(r.fps - 30) < 1e-9
    np.testing.assert_array_equal(r.rotations, m.rotations[::2])
    x = load_bvh(CLIPS / "neutral_01_000.bvh.gz")  # 120 fps
    assert resample(x, 30).num_frames == len(x.rotations[::4])
    # a non-integer rate: 45 fps → 30 fps interpolates; frame 1 lies halfway between source frames 1 and 2
    skel = Skeleton(("a",), (-1,), np.zeros((1, 3)))
    ang = np.deg2rad(np.array([0.0, 10.0, 20.0, 30.0, 40.0]))
    q = np.stack([np.cos(ang / 2), np.zeros(5), np.sin(ang / 2), np.zeros(5)], -1)[:, None]
    t = np.arange(5.0)[:, None, None] * np.ones((1, 1, 3))
    mm = Motion(skel, q, t, 1 / 45, (("Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation"),))
    rr = resample(mm, 30)
    assert rr.num_frames == 3
    np.testing.assert_allclose(rot.yaw(rr.rotations[:, 0]), np.deg2rad([0.0, 15.0, 30.0]), atol=1e-9)
    np.testing.assert_allclose(rr.translations[:, 0, 0], [0.0, 1.5, 3.0], atol=1e-12)

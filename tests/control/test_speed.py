"""Speed scaling that follows the data: stance shares resized by hand-worked frame counts, the bundled
stance-share fit, the feet's fixed rest height in the soft height test, and project_motion asked for a stance."""

import json

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS
from scipy.special import logsumexp

import jaxcontact as jc
from jaxcontact.control import stance_share
from jaxcontact.control.feet import rest_heights, soft_foot_tests
from jaxcontact.control.speed import ground_speed, stance_fit
from jaxcontact.representation import contacts as ct
from jaxcontact.representation.features import FLOOR_SOFTNESS


def _walk40():
    """Left stance on frames 0-9 and 20-29, right on 10-19 and 30-39: each leg's share 0.5."""
    p = np.zeros((40, 2), np.float32)
    p[0:10, 0] = p[20:30, 0] = 1
    p[10:20, 1] = p[30:40, 1] = 1
    return p


def test_stance_share_resizes_every_stance_about_its_middle():
    p = _walk40()
    q = stance_share(p, 0.6)  # 24 of 40 frames a leg: each 10-frame stance becomes 12
    want = np.zeros((40, 2), np.float32)
    want[0:12, 0] = want[19:31, 0] = 1  # the first stance keeps the clip's start; the inner one grows a frame each side
    want[9:21, 1] = want[28:40, 1] = 1  # the last keeps the clip's end
    np.testing.assert_array_equal(q, want)
    q = stance_share(p, 0.4)  # 16 frames a leg: stances of 8
    want = np.zeros((40, 2), np.float32)
    want[0:8, 0] = want[21:29, 0] = 1
    want[11:19, 1] = want[32:40, 1] = 1
    np.testing.assert_array_equal(q, want)


def test_stance_share_keeps_a_swing_and_a_leg_that_never_lifts():
    p = _walk40()
    p[:, 1] = 1  # the right leg stands throughout
    q = stance_share(p, 0.95, min_swing=3)
    np.testing.assert_array_equal(q[:, 1], 1)  # unchanged
    np.testing.assert_array_equal(q[14:17, 0], 0)  # the swing on frames 10-19 keeps its 3 middle frames, 14-16
    assert q[:, 0].mean() == pytest.approx(37 / 40)  # 40 frames less those 3 is the nearest the leg gets
    for bad in (0.0, 1.0, float("nan")):
        with pytest.raises(ValueError, match="share"):
            stance_share(p, bad)


def test_ground_speed_of_a_hand_worked_path():
    root = np.zeros((3, 3))
    root[1, [0, 2]] = (3.0, 4.0)  # 5 cm, then 5 cm more
    root[2, [0, 2]] = (6.0, 8.0)
    assert ground_speed(root) == pytest.approx(10.0 / 2 * 30.0)
    with pytest.raises(ValueError, match="2 frames"):
        ground_speed(root[:1])


def test_the_bundled_fit_is_of_the_bundled_rule_and_falls_with_speed():
    f = stance_fit()
    assert (f.eps_v, f.eps_h) == (ct.EPS_V, ct.EPS_H)
    assert f.per_cm_s < 0 and f.pearson_r < -0.8 and f.clips > 100
    assert f.share_at(100.0) == pytest.approx(f.intercept + 100.0 * f.per_cm_s)
    assert f.covers(100.0) and not f.covers(f.speed_range[1] + 1)


def test_a_fixed_rest_height_does_not_move_with_the_feet():
    """Every foot joint 4 cm up and planted: low. The whole figure raised 6 cm: still low against its own minimum,
    no longer against the rest height it had."""
    pos = np.zeros((30, 4, 3), np.float32)
    pos[..., 1] = 4.0
    raised = pos + np.array([0.0, 6.0, 0.0], np.float32)
    _, low = soft_foot_tests(jnp.asarray(raised), (0, 1, 2, 3))
    assert np.all(np.asarray(low) > 0.98)
    _, low = soft_foot_tests(jnp.asarray(raised), (0, 1, 2, 3), rest=jnp.full(4, 4.0))
    assert np.all(np.asarray(low) < 0.3)  # 6 cm above: past the 5 cm margin
    _, low = soft_foot_tests(jnp.asarray(pos), (0, 1, 2, 3), rest=jnp.full(4, 4.0))
    assert np.all(np.asarray(low) > 0.98)


@pytest.fixture(scope="module")
def walk80():
    m = jc.load_manifold()
    motion = jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    return m, motion.replace(rotations=motion.rotations[:80], translations=motion.translations[:80])


def test_rest_heights_are_the_soft_minimum_of_the_decoded_feet(walk80):
    from jaxcontact.manifold.model import animate

    m, motion = walk80
    clip = jc.encode_motion(motion, m.profile)
    got = np.asarray(rest_heights(m, clip.features, clip.hip))
    y = np.asarray(animate(m, jnp.asarray(clip.features), jnp.asarray(clip.hip)), np.float64)[:, list(m.feet()), 1]
    want = -FLOOR_SOFTNESS * (logsumexp(-y / FLOOR_SOFTNESS, axis=0) - np.log(len(y)))  # float64, by hand
    np.testing.assert_allclose(got, want, atol=1e-3)


def test_project_asked_for_a_stance_share_writes_it_with_the_feet_on_the_floor(walk80, monkeypatch):
    """At most 240 steps of the stance solve here, not STANCE_STEPS (600): on this walk the written shares reach
    within 0.061 of the asked one by step 200 and 0.024 by 260 (from 0.111; the test asks for 0.03 better)."""
    from jaxcontact.control import speed as sp

    monkeypatch.setattr(sp, "STANCE_STEPS", 240)
    m, motion = walk80
    with pytest.raises(ValueError, match="stance"):
        jc.project_motion(motion, speed=1.5, stance="fast", model=m)
    with pytest.raises(ValueError, match="stance"):
        jc.project_motion(motion, speed=1.5, stance=1.2, model=m)
    plain, p_rep = jc.project_motion(motion, speed=1.5, model=m, report=True)
    assert p_rep.stance_asked is None and p_rep.feet_steps == 0
    asked = float(np.mean(p_rep.stance_written)) - 0.08
    out, rep = jc.project_motion(motion, speed=1.5, stance=asked, model=m, report=True)
    labels = jc.encode_motion(out, m.profile)
    np.testing.assert_allclose(rep.stance_written, labels.contacts.mean(axis=0))  # the report is the written file's
    assert rep.feet_steps > 0
    assert max(abs(s - asked) for s in rep.stance_written) < max(abs(s - asked) for s in p_rep.stance_written) - 0.03
    floor = float(jc.encode_motion(plain, m.profile).encoded.floor)
    assert abs(float(labels.encoded.floor) - floor) < 1.0  # no foot pushed through the floor, no figure lifted off it
    assert rep.speed_cm_s == pytest.approx(1.5 * ground_speed(jc.encode_motion(motion, m.profile).encoded.root_pos),
                                           rel=1e-3)
    json.dumps(rep.to_dict(), allow_nan=False)

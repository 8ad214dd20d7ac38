"""Contact labels, body-part graph, dataset adapters, split, statistics and cache."""

import numpy as np
import pytest
from helpers import CLIPS, MOCAP, shared_files

from jaxcontact import load_bvh
from jaxcontact.representation import contacts as ct
from jaxcontact.representation.clip import encode_motion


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


def test_encode_motion_refuses_non_finite_values_naming_joint_and_frame():
    m = load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
    r = np.asarray(m.rotations).copy()
    r[7, 4, 2] = np.nan
    name = m.skeleton.names[4]
    with pytest.raises(ValueError, match=rf"walk.bvh: the rotation of joint '{name}' at frame 7 is not finite \(1 joint-frames"):
        encode_motion(m.replace(rotations=r), source="walk.bvh")
    t = np.asarray(m.translations).copy()
    t[3:5, 0, 1] = np.inf
    with pytest.raises(ValueError, match=rf"the translation of joint '{m.skeleton.names[0]}' at frame 3 is not finite \(2 joint-frames"):
        encode_motion(m.replace(translations=t))


def test_a_foot_sunk_through_the_floor_lifts_nothing_from_the_inputs_rest():
    """Four foot joints at rest 4 cm, standing still. The left foot rises 3 cm on frames 10-17 (a shuffle, not a
    step: under the 5 cm margin) and sinks to -4 cm on frame 25. By the rule's own rest height (a soft minimum the
    sunk frame pulls down) the rise reads as a swing; from the standing clip's rest heights it does not."""
    F = 40
    still = np.zeros((F, 4, 3), np.float32)
    still[..., 1] = 4.0
    edited = still.copy()
    edited[10:18, :2, 1] = 7.0
    edited[25, :2, 1] = -4.0
    feet = (0, 1, 2, 3)
    own = np.asarray(ct.foot_contacts(edited, feet))
    assert not own[12:16, 0].any()  # "lifted" by its own rest height
    rest = np.asarray(ct.foot_rest_heights(still, feet))
    np.testing.assert_allclose(rest, 4.0, atol=1e-4)  # every frame at 4 cm: the soft minimum is 4
    held = np.asarray(ct.contacts_from_rest(edited, feet, rest))
    assert held[10:17, 0].all() and held[:, 1].all()  # 3 cm up: still in contact; the right foot never moves
    assert not held[9, 0] and not held[17, 0]  # ... but for the frames it moves 3 cm on (9 cm², over 1)
    assert not held[24:26, 0].all()  # the sink is an 8 cm step of the foot: not slow

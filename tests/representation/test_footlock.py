"""Foot locking (the IK post-process the paper compares against): the held positions and the two-bone IK
against values worked out by hand, and the locked animation of a hand-built skeleton whose feet slide."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS

from jaxcontact import Skeleton, forward_kinematics, load_bvh
from jaxcontact.core.profiles import get_profile
from jaxcontact.representation.footlock import held_targets, leg_chains, lock_feet, lock_motion, two_bone_ik


def test_held_targets_hold_on_contact_and_release_with_a_half_life():
    """One joint moving +1 per frame along x, in contact on frames 2-4, half-life 1 frame: held at 2 on
    frames 2-4, still 2 on the release frame 5 (offset −3), then 6 − 1.5 and 7 − 0.75."""
    x = np.arange(8, dtype=np.float32)
    xz = np.stack([x, np.zeros_like(x)], -1)[:, None, :]
    c = np.array([0, 0, 1, 1, 1, 0, 0, 0], bool)
    got = np.asarray(held_targets(xz, c, half_life=1.0))[:, 0, 0]
    np.testing.assert_allclose(got, [0, 1, 2, 2, 2, 2, 4.5, 6.25], atol=1e-6)
    # half-life 0: the release frame still holds, the animation's own from the frame after
    np.testing.assert_allclose(np.asarray(held_targets(xz, c, half_life=0.0))[:, 0, 0], [0, 1, 2, 2, 2, 2, 6, 7], atol=1e-6)
    # a leash of 1.5: frame 4 is 2 from the held 2, so the hold is dragged to 4 − 1.5; the release frame to
    # 5 − 1.5, and the offset −1.5 then halves
    got = np.asarray(held_targets(xz, c, half_life=1.0, radius=1.5))[:, 0, 0]
    np.testing.assert_allclose(got, [0, 1, 2, 2, 2.5, 3.5, 5.25, 6.625], atol=1e-6)
    # a contact from the first frame holds frame 0's position; batch axes in front work
    both = np.asarray(held_targets(np.stack([xz, xz]), np.stack([c, np.ones_like(c)]), half_life=1.0))
    np.testing.assert_allclose(both[1, :, 0, 0], 0.0, atol=1e-6)
    np.testing.assert_allclose(both[0, :, 0, 0], [0, 1, 2, 2, 2, 2, 4.5, 6.25], atol=1e-6)


def test_two_bone_ik_against_hand_values():
    """Unit bones, hip at the origin, knee pointing +z: a target √2 below bends the knee 45° off the line,
    at (0, −1/√2, 1/√2); a target 3 below (out of reach) gives the ankle at the leg's full reach on the line."""
    a, b = np.zeros(3, np.float32), np.array([0.0, -1.0, 1.0], np.float32)
    hint = np.array([0.0, 0.0, 1.0], np.float32)
    knee, ankle = two_bone_ik(a, b, np.array([0.0, -np.sqrt(2), 0.0], np.float32), 1.0, 1.0, hint)
    s = 1 / np.sqrt(2)
    np.testing.assert_allclose(np.asarray(knee), [0, -s, s], atol=1e-6)
    np.testing.assert_allclose(np.asarray(ankle), [0, -np.sqrt(2), 0], atol=1e-6)
    # bones 1 and 2, target 2 below: cos = (1 + 4 − 4) / (2 · 1 · 2) = 1/4, the knee at (0, −1/4, √15/4)
    knee, ankle = two_bone_ik(a, b, np.array([0.0, -2.0, 0.0], np.float32), 1.0, 2.0, hint)
    np.testing.assert_allclose(np.asarray(knee), [0, -0.25, np.sqrt(15) / 4], atol=1e-6)
    knee, ankle = two_bone_ik(a, b, np.array([0.0, -3.0, 0.0], np.float32), 1.0, 1.0, hint)
    assert abs(np.asarray(ankle)[1] + 2.0) < 2e-4 and np.abs(np.asarray(ankle)[[0, 2]]).max() < 1e-6
    assert abs(np.linalg.norm(np.asarray(knee)) - 1) < 1e-5 and abs(np.linalg.norm(np.asarray(ankle - knee)) - 1) < 1e-5
    # a straight leg in the animation: the hint says which way the knee goes
    knee, _ = two_bone_ik(a, np.array([0.0, -1.0, 0.0], np.float32), np.array([0.0, -np.sqrt(2), 0.0], np.float32),
                          1.0, 1.0, hint)
    np.testing.assert_allclose(np.asarray(knee), [0, -s, s], atol=1e-3)


# a hand-built skeleton: root, spine, two legs (upper leg, knee, ankle, toe); knees bent 8 cm forward, the
# shin shorter than the thigh
NAMES = ("Hips", "Spine", "UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L", "UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R")
PARENTS = (-1, 0, 0, 2, 3, 4, 0, 6, 7, 8)
OFFSETS = np.array([[0, 0, 0], [0, 10, 0], [10, 0, 0], [0, -40, 8], [0, -36, -8], [0, -6, 12],
                    [-10, 0, 0], [0, -40, 8], [0, -36, -8], [0, -6, 12]], np.float32)
FEET = (4, 5, 8, 9)


def _sliding(frames=14):
    """Identity rotations, the root moving +1 cm per frame along x at 90 cm: every foot slides 1 cm per frame."""
    lq = np.zeros((frames, 10, 4), np.float32)
    lq[..., 0] = 1.0
    t = np.broadcast_to(OFFSETS, (frames, 10, 3)).copy()
    t[:, 0] = np.stack([np.arange(frames), np.full(frames, 90.0), np.zeros(frames)], -1)
    return lq, t


def test_locked_feet_stay_put_on_contact_and_the_rest_is_untouched():
    """Left leg in contact on frames 3-8: its toe (13, 8, 12) and so its ankle (13, 14, 0) keep their ground
    position on those frames (heights as animated), the release frame 9 keeps it, and frame 10 is at
    10 + 10 − 6 · 2^(−1/2) along x (half-life 2); bone lengths are the skeleton's; the right leg, the spine and
    the root are as animated."""
    lq, t = _sliding()
    c = np.zeros((14, 2), bool)
    c[3:9, 0] = True
    legs = leg_chains(Skeleton(NAMES, PARENTS, OFFSETS, ()), FEET)
    assert legs == ((2, 3, 4, 5), (6, 7, 8, 9))
    lq2, gp2 = lock_feet(lq, t, c, parents=PARENTS, legs=legs, half_life=2.0)
    lq2, gp2 = np.asarray(lq2), np.asarray(gp2)
    _, gp = forward_kinematics(PARENTS, lq, t)
    gp = np.asarray(gp)
    for j, want in ((4, [13.0, 14.0, 0.0]), (5, [13.0, 8.0, 12.0])):
        np.testing.assert_allclose(gp2[3:10, j], np.broadcast_to(want, (7, 3)), atol=2e-3)
    np.testing.assert_allclose(gp2[10, 4, 0], 20.0 - 6.0 * 2 ** -0.5, atol=2e-3)
    np.testing.assert_array_equal(lq2[:3], lq[:3])  # before the contact: as animated, bit for bit
    np.testing.assert_array_equal(lq2[:, [0, 1, 5, 6, 7, 8, 9]], lq[:, [0, 1, 5, 6, 7, 8, 9]])
    np.testing.assert_allclose(gp2[:, [0, 1, 6, 7, 8, 9]], gp[:, [0, 1, 6, 7, 8, 9]], atol=1e-5)
    for j in (3, 4, 5):  # FK from the locked rotations keeps each bone's length
        np.testing.assert_allclose(np.linalg.norm(gp2[:, j] - gp2[:, PARENTS[j]], axis=-1), np.linalg.norm(OFFSETS[j]), atol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(lq2, axis=-1), 1.0, atol=1e-5)
    assert np.abs(gp2[3:9, 3] - gp[3:9, 3]).max() > 0.5  # the knee did move to keep the foot planted


def test_lock_is_differentiable_and_batched():
    """Gradients of the locked positions with respect to the rotations are finite and non-zero, and a
    batch of two equals two single calls."""
    lq, t = _sliding()
    c = np.zeros((14, 2), bool)
    c[3:9, 0] = c[5:12, 1] = True
    legs = leg_chains(Skeleton(NAMES, PARENTS, OFFSETS, ()), FEET)
    f = lambda q: jnp.sum(lock_feet(q, t, c, parents=PARENTS, legs=legs)[1][..., 3, :] ** 2)  # noqa: E731
    g = np.asarray(jax.grad(f)(jnp.asarray(lq)))
    assert np.all(np.isfinite(g)) and np.abs(g).max() > 0
    rng = np.random.default_rng(0)
    lq_b = np.stack([lq, lq]) + 0.02 * rng.standard_normal((2,) + lq.shape).astype(np.float32)
    lq_b /= np.linalg.norm(lq_b, axis=-1, keepdims=True)
    c_b = np.stack([c, c[::-1]])
    both = np.asarray(lock_feet(lq_b, np.stack([t, t]), c_b, parents=PARENTS, legs=legs)[1])
    for i in range(2):
        one = np.asarray(lock_feet(lq_b[i], t, c_b[i], parents=PARENTS, legs=legs)[1])
        np.testing.assert_allclose(both[i], one, atol=1e-4)


def test_leg_chains_of_a_bvh_skeleton_and_bad_input():
    m = load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    skel = m.skeleton
    legs = leg_chains(skel, get_profile("bandai").foot_indices(skel))
    assert [tuple(skel.names[j] for j in leg) for leg in legs] == [("UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L"),
                                                                  ("UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R")]
    with pytest.raises(ValueError, match="the toe 'Toes_L' has the parent 'Foot_L', not the ankle 'LowerLeg_L'"):
        leg_chains(Skeleton(NAMES, PARENTS, OFFSETS, ()), (3, 5, 8, 9))
    lq, t = _sliding()
    with pytest.raises(ValueError, match=r"contacts must be \(\.\.\., frames, 2\)"):
        lock_feet(lq, t, np.zeros((13, 2), bool), parents=PARENTS, legs=((2, 3, 4, 5), (6, 7, 8, 9)))
    with pytest.raises(ValueError, match=rf"contacts must be \({m.num_frames}, 2\)"):
        lock_motion(m, get_profile("bandai").foot_indices(skel), np.zeros((5, 2), bool))


def test_lock_motion_on_a_bvh_walk_keeps_every_other_value():
    """A bundled walk (30 fps, cm) locked on its own contact labels with a 5 cm leash: every rotation the
    lock leaves alone keeps the file's float64 value, the legs do change, and on each contact after its
    first frame the toes (the held joints) move less over the ground than in the file."""
    from jaxcontact.representation.clip import encode_motion

    m = load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    clip = encode_motion(m)
    feet = get_profile("bandai").foot_indices(m.skeleton)
    out = lock_motion(m, feet, clip.contacts, radius=5.0)
    names = m.skeleton.names
    legs = [names.index(f"{b}_{s}") for s in "LR" for b in ("UpperLeg", "LowerLeg", "Foot")]
    rest = [j for j in range(len(names)) if j not in legs]
    assert out.rotations.dtype == np.float64
    np.testing.assert_array_equal(out.rotations[:, rest], m.rotations[:, rest])
    np.testing.assert_array_equal(out.translations, m.translations)
    assert np.abs(out.rotations[:, legs] - m.rotations[:, legs]).max() > 1e-4
    before, after = m.global_positions(), out.global_positions()
    for leg, toe in enumerate(feet[1::2]):
        c = clip.contacts[:, leg]
        held = c[1:] & c[:-1]  # frame steps inside a contact
        step = lambda g: np.linalg.norm(np.diff(g[:, toe, [0, 2]], axis=0), axis=-1)[held]  # noqa: E731
        assert held.sum() > 20 and step(after).mean() < 0.5 * step(before).mean(), (step(after).mean(), step(before).mean())


def test_within_reach_against_hand_values():
    """Reach 1 from the origin: a hold at (2, 0, 0) with the animation at the origin slides half-way to
    (1, 0, 0); one within reach stays; with the animation out of reach too, the animation's point; from
    (0, 2, 0) towards (1, 0, 0) the path (s, 2 − 2s) meets the unit sphere first at s = 0.6 (5s² − 8s + 3 = 0)."""
    from jaxcontact.representation.footlock import within_reach

    a, r = np.zeros(3, np.float32), np.ones(1, np.float32)
    cases = [((2, 0, 0), (0, 0, 0), (1, 0, 0), 0.5), ((0.5, 0, 0), (0, 0, 0), (0.5, 0, 0), 0.0),
             ((3, 0, 0), (2, 0, 0), (2, 0, 0), 1.0), ((0, 2, 0), (1, 0, 0), (0.6, 0.8, 0), 0.6)]
    for held, anim, want, s_want in cases:
        p, s = within_reach(a, np.float32(held), np.float32(anim), r)
        np.testing.assert_allclose(np.asarray(p), want, atol=1e-5)
        np.testing.assert_allclose(np.asarray(s), [s_want], atol=1e-5)


def test_a_hold_out_of_reach_slides_and_never_lifts_the_foot():
    """The left leg held from frame 2 to 24 while the root walks on 1 cm per frame: the ankle stays at
    (12, 14) in x, y while the hip joint is within 0.998 of the leg's length of it (to frame 17); after that
    it slides along, at exactly that distance (x = hip − √((0.998 L)² − 76²)), and its height is the
    animation's 14 cm on every frame, the toe's its 8 cm: no hold lifts the foot or locks the knee straight."""
    from jaxcontact.representation.footlock import STRAIGHTEST

    lq, t = _sliding(frames=26)
    c = np.zeros((26, 2), bool)
    c[2:25, 0] = True
    legs = ((2, 3, 4, 5), (6, 7, 8, 9))
    _, gp = lock_feet(lq, t, c, parents=PARENTS, legs=legs, half_life=2.0)
    gp = np.asarray(gp)
    L = np.linalg.norm(OFFSETS[3]) + np.linalg.norm(OFFSETS[4])
    gap = np.sqrt((STRAIGHTEST * L) ** 2 - 76.0 ** 2)
    np.testing.assert_allclose(gp[:, [4, 5], 1], np.broadcast_to([14.0, 8.0], (26, 2)), atol=1e-3)  # ankle, toe
    np.testing.assert_allclose(gp[2:18, 4, 0], 12.0, atol=2e-3)
    hip_x = np.arange(26) + 10.0
    np.testing.assert_allclose(gp[18:25, 4, 0], hip_x[18:25] - gap, atol=2e-3)
    assert 17 - 2 < gap < 18 - 2  # so frame 17 is the last one held in place


def test_a_pitching_foot_rolls_about_its_held_toe():
    """The left foot held from the first frame while it pitches about x by 3° a frame (the root still): the
    toe keeps frame 0's ground position and the animation's height, and the ankle goes where the animated foot
    puts it from there, at the animation's height too (the foot rolls about its toe)."""
    lq, t = _sliding(frames=10)
    t[:, 0] = [0.0, 90.0, 0.0]
    th = np.radians(3.0 * np.arange(10))
    lq[:, 4] = np.stack([np.cos(th / 2), np.sin(th / 2), 0 * th, 0 * th], -1)
    c = np.zeros((10, 2), bool)
    c[:, 0] = True
    _, gp = forward_kinematics(PARENTS, lq, t)
    _, gp2 = lock_feet(lq, t, c, parents=PARENTS, legs=((2, 3, 4, 5), (6, 7, 8, 9)))
    gp, gp2 = np.asarray(gp), np.asarray(gp2)
    assert np.ptp(gp[:, 5, 2]) > 1.0  # the animation's toe does move along z
    np.testing.assert_allclose(gp2[:, 5, [0, 2]], np.broadcast_to(gp[0, 5, [0, 2]], (10, 2)), atol=2e-3)
    np.testing.assert_allclose(gp2[:, [4, 5], 1], gp[:, [4, 5], 1], atol=1e-3)
    np.testing.assert_allclose(gp2[:, 5] - gp2[:, 4], gp[:, 5] - gp[:, 4], atol=2e-3)  # the foot as animated

"""The feet objective of a contact edit: soft contact labels against hand-worked foot paths and the hard
rule, the fixed-latent decode against decode_along, and a gradient that reaches the hip and the latents."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS

import jaxcontact as jc
from jaxcontact.control import decode_along
from jaxcontact.control.feet import (decode_latents, edit_weight, feet_init, feet_steps, path_reference, soft_foot_contacts,
                                     stance_miss, swing_miss, window_latents)
from jaxcontact.representation.contacts import foot_contacts


def test_soft_labels_of_hand_worked_foot_paths():
    """Four foot joints (left ankle, toe, right ankle, toe): the left foot planted on the floor, the right one
    moving 3 cm a frame 12 cm up for frames 10-19; Eq. 2 with ε_v = 1 cm², ε_H = 5 cm."""
    F = 30
    pos = np.zeros((F, 4, 3))
    pos[:, :, 1] = 4.0  # rest height of every joint
    pos[10:20, 2:, 1] = 16.0  # right foot 12 cm above its rest
    pos[:, 2:, 2] = np.concatenate([np.zeros(10), 3.0 * np.arange(1, 11), np.full(10, 30.0)])[:, None]
    c = np.asarray(soft_foot_contacts(jnp.asarray(pos, jnp.float32), (0, 1, 2, 3)))
    assert c.shape == (F, 2)
    assert np.all(c[:, 0] > 0.99)  # planted: both tests pass by a wide margin
    assert np.all(c[11:19, 1] < 0.01)  # 9 cm² a frame and 12 cm up: both fail
    assert np.all(c[:8, 1] > 0.99) and np.all(c[21:, 1] > 0.99)


def test_soft_labels_follow_the_hard_rule_on_a_real_walk():
    clip = jc.encode_motion(jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"))
    feet = clip.joint_index().feet
    pos = jnp.asarray(clip.positions - np.array([0.0, float(clip.encoded.floor), 0.0]), jnp.float32)
    hard = np.asarray(foot_contacts(pos, feet))
    np.testing.assert_array_equal(hard, clip.contacts)  # the labels a clip carries
    soft = np.asarray(soft_foot_contacts(pos, feet))
    assert np.mean((soft > 0.5) == hard) > 0.97
    sharp = np.asarray(soft_foot_contacts(pos, feet, width_v=1e-3, width_h=1e-3))
    assert np.mean((sharp > 0.5) == hard) > 0.995


@pytest.fixture(scope="module")
def walk():
    m = jc.load_manifold()
    motion = jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    clip = jc.encode_motion(motion.replace(rotations=motion.rotations[:80], translations=motion.translations[:80]),
                            m.profile)
    return m, jc.load_fdelta(), clip


def test_fixed_latents_decode_as_decode_along(walk):
    """Two windows (frames 0–63 and 16–79 of 80) decoded one by one and cross-faded by hand with triangle
    weights (numpy, float64): what decode_latents and decode_along give."""
    from jaxcontact.manifold import decode, encode

    m, _, clip = walk
    x, h = jnp.asarray(clip.features).reshape(80, -1), jnp.asarray(clip.hip)
    mus = window_latents(m, x, h)
    assert mus.shape == (2,) + m.latent_shape(64)  # windows at frames 0 and 16 of 80 (the last ends at the end)
    new = h.at[:, 0].multiply(1.3)
    ramp = np.minimum(np.arange(1, 65), np.arange(64, 0, -1)).astype(np.float64)
    want, weight = np.zeros((80, x.shape[1])), np.zeros(80)
    for s in (0, 16):
        mu, _ = encode(m, x[s:s + 64], h[s:s + 64])
        want[s:s + 64] += np.asarray(decode(m, mu, new[s:s + 64]), np.float64) * ramp[:, None]
        weight[s:s + 64] += ramp
    want /= weight[:, None]
    np.testing.assert_allclose(decode_latents(m, mus, new), want, atol=1e-4)
    np.testing.assert_allclose(decode_along(m, x, h, new), want, atol=1e-4)


def test_feet_steps_lower_the_loss_with_gradients_in_the_hip_and_the_latents(walk):
    m, f, clip = walk
    target = jc.control.add_steps(clip.contacts.astype(np.float32), 1)
    mus, state = feet_init(m, clip.features, clip.hip)
    p_ref = path_reference(m, clip.features, clip.hip)
    # the written root's path term (the default's, the integrated hip's, runs in the edit tests)
    s1, loss1 = feet_steps(m, f, mus, clip.hip, target, clip.hip, state, p_ref=p_ref, steps=2, path="written")
    s2, loss2 = feet_steps(m, f, mus, clip.hip, target, clip.hip, s1, p_ref=p_ref, steps=2, path="written")  # same program
    assert int(s2.steps) == 4 and float(loss2) < float(loss1)
    # an Adam step moves each parameter with a gradient by about the learning rate: it reached δ and Δz
    assert float(jnp.abs(s1.delta).max()) > 0.05 and float(jnp.abs(s1.dz).max()) > 0.05
    assert all(bool(jnp.all(jnp.isfinite(a))) for a in jax.tree_util.tree_leaves(s2))


def test_the_path_reference_is_the_files_root_on_the_ground(walk):
    """The input's own features animated along its own hip put the root where the BVH file does, up to where the
    animation starts and faces: each frame's ground distance from the first frame's, and the turn of each
    frame's step, as the file's root translations give them (float64, the file's numbers)."""
    m, _, clip = walk
    ref = np.asarray(path_reference(m, clip.features, clip.hip), np.float64)
    motion = jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    assert motion.skeleton.names[:2] == ("joint_Root", "Hips")  # a still root above the hips, the model's root
    assert not np.any(motion.translations[:, 0]) and not np.any(motion.rotations[:, 0, 1:])
    bvh = motion.translations[:80, 1][:, [0, 2]].astype(np.float64)
    np.testing.assert_allclose(np.linalg.norm(ref - ref[0], axis=1), np.linalg.norm(bvh - bvh[0], axis=1), atol=1e-3)
    a, b = np.diff(ref, axis=0), np.diff(bvh, axis=0)
    turn = np.arctan2(a[:, 1], a[:, 0]) - np.arctan2(b[:, 1], b[:, 0])  # one rotation about y for every step
    turn = np.angle(np.exp(1j * turn))
    assert np.ptp(turn[np.linalg.norm(b, axis=1) > 0.5]) < 2e-3
    with pytest.raises(ValueError, match="p_ref"):
        feet_steps(m, jc.load_fdelta(), *feet_init(m, clip.features, clip.hip)[:1], clip.hip, clip.contacts, clip.hip,
                   feet_init(m, clip.features, clip.hip)[1], steps=1, path="written")


def test_edit_weight_covers_the_frames_near_the_requested_events():
    w = edit_weight(40, [10, 12], radius=3)
    np.testing.assert_array_equal(w[:, 0], w[:, 1])
    np.testing.assert_array_equal(np.flatnonzero(w[:, 0]), np.arange(7, 16))
    assert edit_weight(10, [], radius=3).sum() == 0 and edit_weight(10, [0, 9], radius=3).sum() == 16


def test_the_swing_term_lifts_a_planted_foot():
    """A swing frame of a leg whose ankle and toe stand h cm above their rest heights, the soft "low" test a
    logistic σ(x) of x = (5 − h) / 1 cm. Planted (h = 0, x = 5), "squared", (1 − (1 − σ)²)², has slope in the
    ankle's height −2 (1 − (1 − σ)²)(1 − σ) σ (1 − σ) ≈ −9e-5 a cm (hand-worked, float64), "log", −log((1 − σ)²) =
    2 log(1 + eˣ), has −σ ≈ −0.99; lifted 12 cm (x = −7) the log form's value is 2 log(1 + e⁻⁷) ≈ 1.8e-3."""
    for h in (0.0, 12.0):
        x = 5.0 - h
        s = 1.0 / (1.0 + np.exp(-x))
        either = 1.0 - (1.0 - s) ** 2
        want_sq = -2.0 * either * (1.0 - s) * s * (1.0 - s)  # d/dh of either², through x = 5 − h
        want_log = -s  # d/dh of softplus(x) + softplus(x') for the ankle's x
        logits = lambda ha: jnp.stack([5.0 - ha, jnp.asarray(x, jnp.float32)])  # noqa: E731
        g_sq = float(jax.grad(lambda ha: swing_miss(logits(ha), "squared"))(jnp.float32(h)))
        g_log = float(jax.grad(lambda ha: swing_miss(logits(ha), "log"))(jnp.float32(h)))
        assert g_sq == pytest.approx(want_sq, rel=1e-3, abs=1e-9), (h, g_sq, want_sq)
        assert g_log == pytest.approx(want_log, rel=1e-4, abs=1e-7), (h, g_log, want_log)
        assert float(swing_miss(logits(jnp.float32(h)), "log")) == pytest.approx(2.0 * np.log1p(np.exp(x)), rel=1e-5)
        assert float(swing_miss(logits(jnp.float32(h)), "squared")) == pytest.approx(either**2, rel=1e-5)
    # a joint 40 cm under the margin (a foot pushed far through the floor): finite, slope 1 a logit unit
    deep = jnp.asarray([45.0, 45.0])
    assert np.isfinite(float(swing_miss(deep, "log"))) and float(jax.grad(lambda v: swing_miss(v, "log"))(deep)[0]) == 1.0
    with pytest.raises(ValueError, match="feet_swing must be one of"):
        from jaxcontact.pipeline import edit_motion

        edit_motion(CLIPS / "dataset-1_walk_normal_001.bvh.gz", jc.control.switch_legs, objective="feet", feet_swing="cube")


def test_the_stance_term_keeps_its_gradient_where_the_foot_slides_fast():
    """A stance frame whose soft label is a logistic σ(x) of its margin x: far below the threshold (x = −12, a
    foot sliding about 8 cm a frame) −log σ(x) still has slope −(1 − σ(x)) ≈ −1 in x (hand-worked), where the
    squared form (1 − σ)² has −2σ(1 − σ)² ≈ −1.2e-5; both vanish as the foot comes to rest (x = 12)."""
    for x in (-12.0, 12.0):
        s = 1.0 / (1.0 + np.exp(-x))  # σ(x) in float64
        want_log, want_sq = -(1.0 - s), -2.0 * s * (1.0 - s) ** 2  # d/dx of −log σ and of (1 − σ)²
        g_log = float(jax.grad(lambda v: stance_miss(jax.nn.sigmoid(v), "log"))(x))
        g_sq = float(jax.grad(lambda v: stance_miss(jax.nn.sigmoid(v), "squared"))(x))
        # float32: σ(12) rounds, so near rest the slopes are compared to 1e-7 and 1e-9
        assert g_log == pytest.approx(want_log, rel=1e-4, abs=1e-7), (x, g_log, want_log)
        assert g_sq == pytest.approx(want_sq, rel=1e-3, abs=1e-9), (x, g_sq, want_sq)
    assert abs(float(jax.grad(lambda v: stance_miss(jax.nn.sigmoid(v), "log"))(-12.0))) > 1e4 * abs(
        float(jax.grad(lambda v: stance_miss(jax.nn.sigmoid(v), "squared"))(-12.0)))
    from jaxcontact.pipeline import edit_motion

    with pytest.raises(ValueError, match="feet_stance must be one of"):  # refused before any work
        edit_motion(CLIPS / "dataset-1_walk_normal_001.bvh.gz", jc.control.switch_legs, objective="feet", feet_stance="cubic")
    with pytest.raises(ValueError, match="feet_path must be one of"):
        edit_motion(CLIPS / "dataset-1_walk_normal_001.bvh.gz", jc.control.switch_legs, objective="feet", feet_path="root")
    with pytest.raises(ValueError, match="feet_floor must be one of"):
        edit_motion(CLIPS / "dataset-1_walk_normal_001.bvh.gz", jc.control.switch_legs, objective="feet", feet_floor="low")
    with pytest.raises(ValueError, match="feet_frames must be one of"):
        edit_motion(CLIPS / "dataset-1_walk_normal_001.bvh.gz", jc.control.switch_legs, objective="feet", feet_frames="most")


def test_adds_steps_only_for_new_swings_inside_stances():
    """``adds_steps``: hand-made 20-frame patterns. The library's own ``add_steps`` (and a user's pattern doing the
    same by hand) adds steps; removed, switched, shifted and lengthened swings, a swing at the clip's edge and no
    change do not."""
    from jaxcontact import control
    from jaxcontact.control import feet as ft

    base = np.ones((20, 2), np.float32)
    base[2:6, 0] = 0  # left swings at 2-5, right at 10-13
    base[10:14, 1] = 0
    assert ft.adds_steps(base, control.add_steps(base, 1)) and ft.adds_steps(base, control.add_steps(base, 2))
    new = base.copy()
    new[16:18, 0] = 0  # a swing inside the left leg's last stance, which keeps frames 14-15 and 18-19
    assert ft.adds_steps(base, new)
    edge = base.copy()
    edge[18:, 0] = 0  # a swing reaching the clip's end: no touch-down of it in the clip
    assert not ft.adds_steps(base, edge)
    longer = base.copy()
    longer[6:8, 0] = 0  # the left swing made longer, its touch-down moved
    assert not ft.adds_steps(base, longer)
    assert not ft.adds_steps(base, control.remove_steps(base, 1))
    assert not ft.adds_steps(base, control.switch_legs(base))
    assert not ft.adds_steps(base, control.shift_timing(base, frames=2))
    assert not ft.adds_steps(base, base.copy())

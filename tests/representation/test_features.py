"""Representation, hip integration and reconstruction, against the independent reference FK."""

import jax
import jax.numpy as jnp
import numpy as np
from helpers import CLIPS, MOCAP, reference_30fps_cm

from jaxcontact import Skeleton, load_bvh
from jaxcontact import rotations as rot
from jaxcontact.core.skeleton import forward_kinematics
from jaxcontact.representation import features as ft
from jaxcontact.representation.clip import encode_motion


def hip_path_error(path, frames=None):
    m = load_bvh(path)
    clip = encode_motion(m)
    names, ref = reference_30fps_cm(path)
    if frames:
        ref = ref[:frames]
    F = ref.shape[0]
    hip_ref = ref[:, names.index(clip.profile.root)][:, [0, 2]]
    enc = clip.encoded
    start = np.array([hip_ref[0, 0], 0.0, hip_ref[0, 1]])
    pos, yaw = ft.integrate_hip(enc.hip[:F], start, enc.root_yaw[0])
    return np.linalg.norm(np.asarray(pos)[:, [0, 2]] - hip_ref, axis=-1), F


def test_integrating_hip_reproduces_root_path_fixture():
    err, F = hip_path_error(CLIPS / "dataset-2_walk_normal_001.bvh.gz")
    assert F == 273 and err[-1] < 1.0 and err.max() < 1.0


def test_integrating_hip_reproduces_root_path_300_frames(mocap):
    err, F = hip_path_error(MOCAP / "100style-excerpt" / "Neutral_FW.bvh", frames=300)
    assert F == 300 and err[-1] < 1.0


def synthetic_walker(F=40, speed=3.0):
    """Hips, left/right hip, left/right shoulder, two feet. Across = +Z, so the character faces -X
    (forward = across × up) and walks along -X at ``speed`` cm per frame."""
    names = ("Hips", "LHip", "RHip", "Chest", "LSh", "RSh", "LFoot", "LToe", "RFoot", "RToe")
    parents = (-1, 0, 0, 0, 3, 3, 1, 6, 2, 8)
    offsets = np.array([[0, 90, 0], [0, 0, 10], [0, 0, -10], [0, 40, 0], [0, 0, 15], [0, 0, -15],
                        [0, -80, 0], [-5, -8, 0], [0, -80, 0], [-5, -8, 0]], float)
    skel = Skeleton(names, parents, offsets)
    q = np.zeros((F, 10, 4))
    q[..., 0] = 1
    t = np.broadcast_to(offsets, (F, 10, 3)).copy()
    t[:, 0] = np.stack([-speed * np.arange(F), np.full(F, 90.0), np.zeros(F)], -1)
    return skel, q, t


def test_features_by_hand():
    skel, q, t = synthetic_walker()
    gq, gp = forward_kinematics(skel.parents, q, t)
    idx = ft.JointIndex(feet=(6, 7, 8, 9), hips=(1, 2), shoulders=(4, 5))
    enc = ft.encode(gq, gp, idx)
    # the toes are the lowest joints: 90 - 80 - 8 = 2 cm, so the floor is 2 cm
    np.testing.assert_allclose(enc.floor, 2.0, atol=1e-5)
    np.testing.assert_allclose(enc.root_yaw, -np.pi / 2, atol=1e-5)  # facing -X
    np.testing.assert_allclose(enc.hip, np.tile([0.0, 3.0, 0.0], (40, 1)), atol=1e-5)  # forward 3 cm/frame
    f = np.asarray(enc.features)
    # the left toe: world offset from the hips (-5, -88, 10): 5 cm in front (+Z), 10 cm to the left (+X)
    np.testing.assert_allclose(f[:, 7, 0:3], np.tile([10.0, 0.0, 5.0], (40, 1)), atol=1e-4)
    np.testing.assert_allclose(f[:, 0, 0:3], np.tile([0.0, 88.0, 0.0], (40, 1)), atol=1e-4)
    np.testing.assert_allclose(f[:, :, 3:6], np.broadcast_to([0.0, 0.0, 3.0], (40, 10, 3)), atol=1e-4)
    # every joint has the identity world rotation; its z axis (world +Z) is the character's left, +X
    np.testing.assert_allclose(f[:, :, 6:9], np.broadcast_to([1.0, 0.0, 0.0], (40, 10, 3)), atol=1e-5)
    np.testing.assert_allclose(f[:, :, 9:12], np.broadcast_to([0.0, 1.0, 0.0], (40, 10, 3)), atol=1e-5)


def test_hip_signal_turning_by_hand():
    # a root walking a circle of radius 100 cm, 0.05 rad per frame, facing along the tangent
    F, w, r = 50, 0.05, 100.0
    th = w * np.arange(F)
    pos = np.stack([r * (1 - np.cos(th)), np.zeros(F), r * np.sin(th)], -1)  # starts at 0 facing +Z, turning left
    h = np.asarray(ft.hip_signal(pos, th))
    chord = 2 * r * np.sin(w / 2)
    # displacement over one frame in the frame of t: chord length, turned by w/2 towards +X (left)
    np.testing.assert_allclose(h[:-1, 0], chord * np.sin(w / 2), atol=1e-4)
    np.testing.assert_allclose(h[:-1, 1], chord * np.cos(w / 2), atol=1e-4)
    np.testing.assert_allclose(h[:, 2], w, atol=1e-6)
    p2, y2 = ft.integrate_hip(h, pos[0], th[0])
    np.testing.assert_allclose(p2, pos, atol=1e-3)


def test_padding_does_not_change_valid_frames():
    """A clip padded to 256 frames with its length given encodes its valid frames as the unpadded clip does
    (encode on the exact-length arrays, no padding, no length)."""
    clip = encode_motion(load_bvh(CLIPS / "Neutral_FW_first300.bvh.gz"))
    gq, gp = clip.motion.global_transforms()
    F = len(gq)
    assert F == 150
    from jaxcontact.core.batching import pad_frames

    idx = ft.joint_index(clip.motion.skeleton, clip.profile)
    plain = ft.encode(gq, gp, idx)
    enc = ft.encode(pad_frames(gq, 256)[None], pad_frames(gp, 256)[None], idx, length=np.array([F]))
    for name, a, b, tol in (("features", enc.features, plain.features, 1e-4), ("hip", enc.hip, plain.hip, 1e-5),
                            ("root_pos", enc.root_pos, plain.root_pos, 1e-4), ("root_yaw", enc.root_yaw, plain.root_yaw, 1e-6)):
        err = np.abs(np.asarray(a)[0, :F] - np.asarray(b)).max()
        assert err < tol, (name, err)
    assert abs(float(np.asarray(enc.floor)[0]) - float(plain.floor)) < 1e-5
    # the padded frames repeat the last one, which a length-unaware encode would count: the floor (a soft
    # minimum over time) and the last valid velocity differ without the length
    blind = ft.encode(pad_frames(gq, 256), pad_frames(gp, 256), idx)
    assert np.abs(np.asarray(blind.features)[F - 1, :, 3:6] - np.asarray(plain.features)[F - 1, :, 3:6]).max() > 1e-3


def test_feature_gradients_finite():
    clip = encode_motion(load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz"))
    m = clip.motion
    idx = ft.joint_index(m.skeleton, clip.profile)
    q = jnp.asarray(m.rotations[:64], jnp.float32)
    t = jnp.asarray(m.translations[:64], jnp.float32)

    def loss(q):
        gq, gp = forward_kinematics(m.skeleton.parents, rot.normalize(q), t)
        enc = ft.encode(gq, gp, idx)
        return jnp.sum(enc.features ** 2) * 1e-4 + jnp.sum(enc.hip ** 2) + enc.floor

    g = jax.jit(jax.grad(loss))(q)
    assert np.all(np.isfinite(np.asarray(g))) and float(jnp.abs(g).max()) > 0
    # including a frame where a joint does not move (zero velocity) and the identity pose
    q0 = jnp.zeros_like(q).at[..., 0].set(1.0)
    g0 = jax.jit(jax.grad(loss))(q0)
    assert np.all(np.isfinite(np.asarray(g0)))


def test_soft_min_and_facing_yaw_on_changing_inputs(x64):
    """soft_min against its formula on random data (with and without a valid length); facing_yaw of hips and
    shoulders turning at a constant rate follows the turn (Gaussian smoothing keeps a steady turn's heading
    away from the clip's ends)."""
    rng = np.random.default_rng(7)
    x = rng.normal(size=(3, 40)) * 5
    s = 0.5
    want = -s * np.log(np.mean(np.exp(-x / s), axis=-1))
    np.testing.assert_allclose(ft.soft_min(jnp.asarray(x), s), want, atol=1e-10)
    n = np.array([40, 10, 1])
    want_n = [-s * np.log(np.mean(np.exp(-x[i, : n[i]] / s))) for i in range(3)]
    np.testing.assert_allclose(ft.soft_min(jnp.asarray(x), s, length=jnp.asarray(n)), want_n, atol=1e-10)
    assert np.all(np.asarray(ft.soft_min(jnp.asarray(x), s)) >= x.min(-1) - 1e-12)
    # a body turning at 0.05 rad per frame: left hip/shoulder at +X·R(θ), right at −X·R(θ); facing is +Z·R(θ)
    F = 120
    theta = 0.3 + 0.05 * np.arange(F)
    left = np.stack([np.cos(theta), np.zeros(F), -np.sin(theta)], -1)  # R_y(θ) applied to +X
    pos = np.zeros((F, 5, 3))
    pos[:, 1], pos[:, 2], pos[:, 3], pos[:, 4] = 10 * left, -10 * left, 20 * left, -20 * left
    idx = ft.JointIndex(feet=(0, 0, 0, 0), hips=(1, 2), shoulders=(3, 4))
    yaw = np.asarray(ft.facing_yaw(jnp.asarray(pos), idx))
    inner = slice(40, 80)  # three σ from both ends
    np.testing.assert_allclose(np.angle(np.exp(1j * (yaw[inner] - theta[inner]))), 0.0, atol=1e-9)

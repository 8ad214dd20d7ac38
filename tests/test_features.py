"""Representation, hip integration and reconstruction, against the independent reference FK."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import bvh_reference
from conftest import CLIPS, MOCAP, shared_files
from jaxcontact import Motion, Skeleton, load_bvh
from jaxcontact import features as ft
from jaxcontact import rotations as rot
from jaxcontact.clip import decode_clip, encode_motion
from jaxcontact.profiles import detect_profile
from jaxcontact.skeleton import forward_kinematics

FIXTURES = ["dataset-1_walk_normal_001.bvh.gz", "dataset-2_walk_normal_001.bvh.gz", "neutral_01_000.bvh.gz",
            "angry_13_000.bvh.gz", "Neutral_FW_first300.bvh.gz"]


def reference_30fps_cm(path):
    """Global positions from the file text at 30 fps in cm, keyed by joint name."""
    text = bvh_reference.read_text(path)
    names, _, _, _, _, frame_time = bvh_reference.parse(text)
    gp = bvh_reference.fk(text)
    step = int(round(1 / frame_time / 30))
    m = load_bvh(path)
    scale = detect_profile(m.skeleton).scale
    return names, gp[::step] * scale


def reconstruction_errors(path, mode):
    names, ref = reference_30fps_cm(path)
    clip = encode_motion(load_bvh(path))
    out = decode_clip(clip, mode)
    got = out.global_positions() * clip.profile.scale
    cols = [names.index(n) for n in out.skeleton.names]
    assert got.shape[0] == ref.shape[0]
    return np.linalg.norm(got - ref[:, cols], axis=-1)


@pytest.mark.parametrize("name", FIXTURES)
@pytest.mark.parametrize("mode", ["rotation", "position", "velocity"])
def test_reconstruction_on_fixtures(name, mode):
    err = reconstruction_errors(CLIPS / name, mode)
    limit = 0.1 if mode == "rotation" else 1.0
    assert err.mean() < limit, (name, mode, err.mean())


def test_reconstruction_every_shared_bandai_and_100style_clip(mocap):
    files = shared_files("bandai-namco-1/**/*.bvh*")[::6] + shared_files("100style-excerpt/*.bvh")
    for f in files:
        for mode, limit in (("rotation", 0.1), ("velocity", 1.0)):
            assert reconstruction_errors(f, mode).mean() < limit, (f, mode)


def test_reconstructed_file_keeps_world_frame_and_units(tmp_path):
    from jaxcontact import save_bvh

    path = CLIPS / "neutral_01_000.bvh.gz"  # CMU units, 120 fps
    out = decode_clip(encode_motion(load_bvh(path)), "velocity")
    save_bvh(tmp_path / "r.bvh", out)
    back = load_bvh(tmp_path / "r.bvh")
    assert abs(back.fps - 30) < 1e-6
    names, ref = reference_30fps_cm(path)
    ref_units = ref / 5.644
    got = back.global_positions()
    cols = [names.index(n) for n in back.skeleton.names]
    assert np.abs(got - ref_units[:, cols]).max() < 0.01  # CMU units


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
    clip = encode_motion(load_bvh(CLIPS / "Neutral_FW_first300.bvh.gz"))
    gq, gp = clip.motion.global_transforms()
    F = len(gq)
    from jaxcontact.skeleton import pad_frames

    enc = ft.encode(pad_frames(gq, 256)[None], pad_frames(gp, 256)[None], ft.joint_index(clip.motion.skeleton, clip.profile),
                    length=np.array([F]))
    np.testing.assert_allclose(np.asarray(enc.features)[0, :F], clip.encoded.features, atol=1e-4)
    np.testing.assert_allclose(np.asarray(enc.hip)[0, :F], clip.encoded.hip, atol=1e-5)
    np.testing.assert_allclose(np.asarray(enc.floor)[0], clip.encoded.floor, atol=1e-5)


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


def test_resample_rates():
    m = load_bvh(CLIPS / "Neutral_FW_first300.bvh.gz")  # 60 fps
    r = ft.resample(m, 30)
    assert r.num_frames == 150 and abs(r.fps - 30) < 1e-9
    np.testing.assert_array_equal(r.rotations, m.rotations[::2])
    x = load_bvh(CLIPS / "neutral_01_000.bvh.gz")  # 120 fps
    assert ft.resample(x, 30).num_frames == len(x.rotations[::4])
    # a non-integer rate: 45 fps → 30 fps interpolates; frame 1 lies halfway between source frames 1 and 2
    skel = Skeleton(("a",), (-1,), np.zeros((1, 3)))
    ang = np.deg2rad(np.array([0.0, 10.0, 20.0, 30.0, 40.0]))
    q = np.stack([np.cos(ang / 2), np.zeros(5), np.sin(ang / 2), np.zeros(5)], -1)[:, None]
    t = np.arange(5.0)[:, None, None] * np.ones((1, 1, 3))
    mm = Motion(skel, q, t, 1 / 45, (("Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation"),))
    rr = ft.resample(mm, 30)
    assert rr.num_frames == 3
    np.testing.assert_allclose(rot.yaw(rr.rotations[:, 0]), np.deg2rad([0.0, 15.0, 30.0]), atol=1e-9)
    np.testing.assert_allclose(rr.translations[:, 0, 0], [0.0, 1.5, 3.0], atol=1e-12)


def test_velocity_drift_gain_bounds_the_drift_of_biased_velocities():
    from jaxcontact.reconstruct import decode

    clip = encode_motion(load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz"))
    enc, skel = clip.encoded, clip.motion.skeleton
    f = np.asarray(enc.features)
    F = f.shape[0]

    def root_y(features, k):
        _, root, _ = decode(features, enc.hip, skel.offsets, np.asarray(enc.root_pos)[0], np.asarray(enc.root_yaw)[0],
                            parents=skel.parents, main_child=tuple(clip.main_children()), mode="velocity", drift_gain=k)
        return np.asarray(root)[:, 1]

    exact = root_y(f, 0.0)
    # exact velocities: any gain reconstructs the same motion
    np.testing.assert_allclose(root_y(f, 0.2), exact, atol=1e-3)
    biased = f.copy()
    biased[..., 4] += 0.3  # every joint rises 0.3 cm per frame too fast
    # the paper's rule integrates the bias: 0.3 cm × t
    np.testing.assert_allclose(root_y(biased, 0.0) - exact, 0.3 * np.arange(F), atol=1e-2)
    # with k = 0.2 the error e_{t+1} = (1 − k)(e_t + b) settles at (1 − k) b / k = 1.2 cm
    err = root_y(biased, 0.2) - exact
    assert np.all(err <= 1.2 + 1e-3) and abs(err[-1] - 1.2) < 1e-2

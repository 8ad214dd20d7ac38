"""Representation, hip integration and reconstruction, against the independent reference FK."""

import numpy as np
import pytest
from helpers import CLIPS, reference_30fps_cm, sample_files, shared_files

from jaxcontact import InferenceRules, load_bvh
from jaxcontact.representation.clip import decode_clip, encode_motion

FIXTURES = ["dataset-1_walk_normal_001.bvh.gz", "dataset-2_walk_normal_001.bvh.gz", "neutral_01_000.bvh.gz",
            "angry_13_000.bvh.gz", "Neutral_FW_first300.bvh.gz"]


def reconstruction_errors(path, mode):
    names, ref = reference_30fps_cm(path)
    clip = encode_motion(load_bvh(path))
    out = decode_clip(clip, InferenceRules(mode=mode))
    got = out.global_positions() * clip.profile.scale
    cols = [names.index(n) for n in out.skeleton.names]
    assert got.shape[0] == ref.shape[0]
    return np.linalg.norm(got - ref[:, cols], axis=-1)


# each mode on each of the three skeletons (Bandai, Xia/CMU, 100STYLE), every fixture twice: 10 of the 15
# pairs (all of them and every other bundled and shared clip: ``python experiments/check_all_clips.py``)
FIXTURE_MODES = [(FIXTURES[0], "rotation"), (FIXTURES[2], "rotation"), (FIXTURES[4], "rotation"),
                 (FIXTURES[1], "position"), (FIXTURES[3], "position"), (FIXTURES[4], "position"),
                 (FIXTURES[0], "velocity"), (FIXTURES[1], "velocity"), (FIXTURES[3], "velocity"), (FIXTURES[2], "velocity")]


@pytest.mark.parametrize("name,mode", FIXTURE_MODES)
def test_reconstruction_on_fixtures(name, mode):
    """Every joint of every frame comes back to the independent reader's FK within 2e-3 cm (float32; the
    measured worst is 4e-4 cm)."""
    err = reconstruction_errors(CLIPS / name, mode)
    assert err.max() < 2e-3, (name, mode, err.max())


def test_reconstruction_of_a_sample_of_shared_clips(mocap):
    """Four clips of each Bandai set and three of 100STYLE (every clip: ``python experiments/check_all_clips.py``)."""
    files = [f for d in ("bandai-namco-1", "bandai-namco-2", "100style-excerpt")
             for f in sample_files(shared_files(f"{d}/**/*.bvh*"), 3 if d.startswith("100") else 4, seed=1)]
    assert len(files) == 11
    for f in files:
        for mode in ("rotation", "velocity"):
            err = reconstruction_errors(f, mode)
            assert err.max() < 5e-3, (f, mode, err.max())


def test_reconstructed_file_keeps_world_frame_and_units(tmp_path):
    from jaxcontact import save_bvh

    path = CLIPS / "neutral_01_000.bvh.gz"  # CMU units, 120 fps
    out = decode_clip(encode_motion(load_bvh(path)))
    save_bvh(tmp_path / "r.bvh", out)
    back = load_bvh(tmp_path / "r.bvh")
    assert abs(back.fps - 30) < 1e-6
    names, ref = reference_30fps_cm(path)
    ref_units = ref / 5.644
    got = back.global_positions()
    cols = [names.index(n) for n in back.skeleton.names]
    assert np.abs(got - ref_units[:, cols]).max() < 0.01  # CMU units


def test_correct_bone_lengths_against_a_joint_by_joint_loop(x64):
    """Supplement Eq. 1 on noisy positions with wrong bone lengths, against a float64 loop in index order:
    p'_i = p'_parent + b_i · (p_i − p'_parent) / |p_i − p'_parent|."""
    from jaxcontact.representation.reconstruct import correct_bone_lengths

    m = load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
    parents = m.skeleton.parents
    rng = np.random.default_rng(4)
    p = m.global_positions()[:5] + rng.normal(scale=3.0, size=(5, len(parents), 3))
    lengths = np.linalg.norm(np.asarray(m.skeleton.offsets), axis=-1) * rng.uniform(0.8, 1.2, len(parents))
    got = np.asarray(correct_bone_lengths(p, parents, lengths))
    want = p.copy()
    for i, j in enumerate(parents):
        if j >= 0:
            d = p[:, i] - want[:, j]
            want[:, i] = want[:, j] + lengths[i] * d / np.linalg.norm(d, axis=-1, keepdims=True)
    np.testing.assert_allclose(got, want, atol=1e-9)
    bones = np.linalg.norm(got[:, 1:] - got[:, [q for q in parents[1:]]], axis=-1)
    np.testing.assert_allclose(bones, np.broadcast_to(lengths[1:], bones.shape), atol=1e-9)


def test_position_mode_follows_moved_positions_and_restores_bone_lengths():
    """Move one bone's child in the position features (a new direction, 1.5× the length): the position mode
    aims the bone at the moved child and puts it at the skeleton's bone length; the rotation mode, which
    ignores positions, does not move."""
    clip = encode_motion(load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz"))
    skel = clip.motion.skeleton
    knee = skel.index("LowerLeg_L")  # its parent is the upper leg (hip joint)
    hip_j = skel.parents[knee]
    f = np.array(clip.encoded.features)
    shift = np.array([6.0, 2.0, -4.0], np.float32)  # root frame, cm
    p = f[:, :, 0:3]
    moved = p[:, knee] + shift
    f[:, knee, 0:3] = p[:, hip_j] + 1.5 * (moved - p[:, hip_j])
    enc = clip.encoded._replace(features=f)
    base = decode_clip(clip, InferenceRules(mode="position")).global_positions()
    out = decode_clip(clip, InferenceRules(mode="position"), enc).global_positions()
    rot = decode_clip(clip, InferenceRules(mode="rotation"), enc).global_positions()
    np.testing.assert_allclose(rot, decode_clip(clip, InferenceRules(mode="rotation")).global_positions(), atol=1e-4)
    # expected knee: from the reconstructed hip joint, along the moved direction (rotated into the world by the
    # heading, as the features are in the root frame), at the skeleton's bone length
    bone = float(np.linalg.norm(np.asarray(skel.offsets)[knee]))
    yaw = np.asarray(clip.encoded.root_yaw)
    direction = (moved - p[:, hip_j]) / np.linalg.norm(moved - p[:, hip_j], axis=-1, keepdims=True)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    world_dir = np.concatenate([c * direction[:, :1] + s * direction[:, 2:], direction[:, 1:2],
                                -s * direction[:, :1] + c * direction[:, 2:]], axis=1)
    want = out[:, hip_j] + bone * world_dir
    np.testing.assert_allclose(out[:, knee], want, atol=2e-3)
    assert np.abs(out[:, knee] - base[:, knee]).max() > 3.0  # it really moved
    np.testing.assert_allclose(np.linalg.norm(out[:, knee] - out[:, hip_j], axis=-1), bone, atol=2e-3)

"""Representation, hip integration and reconstruction, against the independent reference FK."""

import numpy as np
import pytest
from helpers import CLIPS, reference_30fps_cm, sample_files, shared_files

from jaxcontact import load_bvh
from jaxcontact.representation.clip import decode_clip, encode_motion

FIXTURES = ["dataset-1_walk_normal_001.bvh.gz", "dataset-2_walk_normal_001.bvh.gz", "neutral_01_000.bvh.gz",
            "angry_13_000.bvh.gz", "Neutral_FW_first300.bvh.gz"]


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
    out = decode_clip(encode_motion(load_bvh(path)), "velocity")
    save_bvh(tmp_path / "r.bvh", out)
    back = load_bvh(tmp_path / "r.bvh")
    assert abs(back.fps - 30) < 1e-6
    names, ref = reference_30fps_cm(path)
    ref_units = ref / 5.644
    got = back.global_positions()
    cols = [names.index(n) for n in back.skeleton.names]
    assert np.abs(got - ref_units[:, cols]).max() < 0.01  # CMU units


def test_velocity_drift_gain_bounds_the_drift_of_biased_velocities():
    from jaxcontact.representation.reconstruct import decode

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

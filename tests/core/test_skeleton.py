"""Forward kinematics against an independent float64 numpy FK built from the file text."""

import bvh_reference
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS, MOCAP, fixture_clips, sample_files, shared_files

from jaxcontact import (
    Skeleton,
    forward_kinematics,
    forward_kinematics_loop,
    global_to_local,
    load_bvh,
)
from jaxcontact import rotations as rot

DATASETS = ["bandai-namco-1", "bandai-namco-2", "xia-cmu", "100style-excerpt"]


def check_fk(path):
    ref = bvh_reference.fk(bvh_reference.read_text(path))
    m = load_bvh(path)
    with jax.enable_x64(True):
        gp64 = m.global_positions()
    assert gp64.dtype == np.float64
    err64 = np.abs(gp64 - ref).max()
    gp32 = m.global_positions()
    assert gp32.dtype == np.float32
    err32 = np.abs(gp32 - ref).max()
    return err64, err32


@pytest.mark.parametrize("dataset", DATASETS)
def test_fk_of_a_sample_of_shared_clips(dataset, mocap):
    """Twelve clips of each set (every clip: ``python experiments/check_all_clips.py``)."""
    files = sample_files(shared_files(f"{dataset}/**/*.bvh*"), 12)
    assert files, f"no BVH files under {MOCAP / dataset}"
    worst64 = worst32 = 0.0
    for f in files:
        e64, e32 = check_fk(f)
        assert e64 < 1e-9, (f, e64)
        assert e32 < 1e-3, (f, e32)
        worst64, worst32 = max(worst64, e64), max(worst32, e32)


@pytest.mark.parametrize("path", fixture_clips(), ids=lambda p: p.name)
def test_fk_bundled_clips(path):
    e64, e32 = check_fk(path)
    assert e64 < 1e-9 and e32 < 1e-3


def random_tree(rng, J):
    parents = [-1] + [int(rng.integers(0, j)) for j in range(1, J)]
    return tuple(parents)


def test_levels_equal_loop_and_inverse(x64):
    rng = np.random.default_rng(0)
    for J in (1, 2, 7, 23):
        parents = random_tree(rng, J)
        q = rng.normal(size=(5, 4, J, 4))
        q /= np.linalg.norm(q, axis=-1, keepdims=True)
        t = rng.normal(size=(5, 4, J, 3))
        gq, gp = forward_kinematics(parents, q, t)
        lq, lp = forward_kinematics_loop(parents, q, t)
        np.testing.assert_allclose(gq, lq, atol=1e-12)
        np.testing.assert_allclose(gp, lp, atol=1e-12)
        bq, bt = global_to_local(parents, gq, gp)
        np.testing.assert_allclose(np.abs(np.sum(bq * q, -1)), 1, atol=1e-12)
        np.testing.assert_allclose(bt, t, atol=1e-12)


def test_fk_by_hand(x64):
    # a two-bone chain: root at (1, 0, 0) turned 90° about +Y; child offset (0, 0, 2); grandchild (0, 1, 0)
    # with the child turned 90° about +X. +Y·90° maps +Z to +X; +X·90° maps +Y to +Z.
    parents = (-1, 0, 1)
    q = np.array([rot.from_yaw(np.pi / 2), rot.from_axis_angle(np.array([1.0, 0, 0]), np.pi / 2), [1.0, 0, 0, 0]])
    t = np.array([[1.0, 0, 0], [0, 0, 2], [0, 1, 0]])
    gq, gp = forward_kinematics(parents, q, t)
    # child: (0, 0, 2) turned by Ry(90) → (2, 0, 0), so at (3, 0, 0)
    # grandchild: parent global = Ry(90)·Rx(90); (0,1,0) → Rx: (0,0,1) → Ry: (1,0,0); so at (4, 0, 0)
    np.testing.assert_allclose(gp, [[1, 0, 0], [3, 0, 0], [4, 0, 0]], atol=1e-12)


def test_fk_jit_vmap_grad():
    m = load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
    parents = m.skeleton.parents
    q = jnp.asarray(m.rotations[:8], jnp.float32)
    t = jnp.asarray(m.translations[:8], jnp.float32)
    batched = jax.vmap(lambda a, b: forward_kinematics(parents, a, b)[1])(q[None].repeat(3, 0), t[None].repeat(3, 0))
    assert batched.shape == (3, 8, 22, 3)
    np.testing.assert_allclose(batched[1], forward_kinematics(parents, q, t)[1], atol=1e-4)

    def loss(q):
        return jnp.sum(forward_kinematics(parents, rot.normalize(q), t)[1][:, 17] ** 2)

    g = jax.jit(jax.grad(loss))(q)
    assert np.all(np.isfinite(np.asarray(g))) and np.abs(np.asarray(g)).max() > 0


def test_fk_compiles_once_across_clip_lengths():
    # global_positions pads to a bucket size: clips of nearby lengths share one compiled FK
    m = load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz")
    m.global_positions()
    before = forward_kinematics._cache_size()
    for F in (130, 150, 170, 190):
        short = m.replace(rotations=m.rotations[:F], translations=m.translations[:F])
        assert short.global_positions().shape == (F, 22, 3)
    assert forward_kinematics._cache_size() == before


def test_skeleton_validation():
    with pytest.raises(ValueError, match="parents must come before"):
        Skeleton(("a", "b"), (-1, 1), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="duplicate"):
        Skeleton(("a", "a"), (-1, 0), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="offsets must have shape"):
        Skeleton(("a", "b"), (-1, 0), np.zeros((3, 3)))
    s = Skeleton(("root", "mid", "leaf"), (-1, 0, 1), np.arange(9.0).reshape(3, 3))
    assert s.subset([0, 2]).parents == (-1, 0)
    with pytest.raises(KeyError, match="no joint named"):
        s.index("nope")


def test_skeleton_is_a_pytree_with_static_structure():
    s = Skeleton(("root", "leaf"), (-1, 0), np.ones((2, 3)))
    leaves, treedef = jax.tree_util.tree_flatten(s)
    assert len(leaves) == 1 and leaves[0].shape == (2, 3)
    doubled = jax.jit(lambda s: jax.tree_util.tree_map(lambda x: 2 * x, s))(s)
    assert doubled.names == s.names and float(doubled.offsets[0, 0]) == 2.0

"""The Eq. 6 solve's Jacobian of f_δ along a smooth hip change, built from one tangent per group of columns
that never share an output frame: hand-worked groups, and the full forward-mode Jacobian (float64) of the
plain composition on a real walk, in δ and in the start and f_δ's own parameters."""

import jax
import jax.numpy as jnp
import numpy as np
from helpers import CLIPS

import jaxcontact as jc
from jaxcontact.control import edit as E


def test_receptive_radius_and_groups_by_hand():
    f = jc.load_fdelta()
    assert f.config.kernels == (11, 5, 5, 5, 1) and E.receptive_radius(f) == 5 + 2 + 2 + 2 + 0
    # four columns on 20 frames, non-zero at frames 0-1, 3-4, 9-10 and 18-19; radius 2: they reach 0-3, 1-6,
    # 7-12 and 16-19; column 1 overlaps column 0 (frames 1-3), column 2 overlaps neither, column 3 fits group 0
    basis = np.zeros((20, 4), np.float32)
    for k, rows in enumerate(((0, 1), (3, 4), (9, 10), (18, 19))):
        basis[list(rows), k] = 0.5
    group, groups, reach = E.column_groups(basis, 2)
    assert groups == 2 and group.tolist() == [0, 1, 0, 0]
    assert [np.flatnonzero(reach[:, k]).tolist() for k in (0, 3)] == [[0, 1, 2, 3], [16, 17, 18, 19]]
    assert np.flatnonzero(reach[:, 2]).tolist() == list(range(7, 13))


def test_the_grouped_jacobian_is_the_full_one(x64):
    f64 = lambda t: jax.tree_util.tree_map(  # noqa: E731
        lambda a: jnp.asarray(a, jnp.float64) if getattr(a, "dtype", None) == np.float32 else a, t)
    f = f64(jc.load_fdelta())
    clip = jc.encode_motion(jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz").frames(0, 96))
    h0 = jnp.asarray(clip.hip, jnp.float64)
    T, s = h0.shape[0], 3.0
    K = len(E.knots(T, s))
    d = jnp.asarray(0.3 * np.random.default_rng(0).standard_normal((K, 3)))
    plain = lambda fd, hh, dd: E.probability(fd, hh + E.smooth_change(fd, dd, T, s))  # noqa: E731
    fast = lambda fd, hh, dd: E._probability_along(fd, hh, dd, s)  # noqa: E731
    np.testing.assert_array_equal(np.asarray(fast(f, h0, d)), np.asarray(plain(f, h0, d)))
    want = np.asarray(jax.jacfwd(plain, argnums=2)(f, h0, d))
    assert want.shape == (T, 2, K, 3) and np.abs(want).max() > 0.1
    np.testing.assert_allclose(np.asarray(jax.jacfwd(fast, argnums=2)(f, h0, d)), want, rtol=0, atol=1e-12)
    # reverse mode (the solver's gradient) and the other arguments' parts
    loss = lambda g: lambda fd, hh, dd: jnp.sum(jnp.sin(3.0 * g(fd, hh, dd)))  # noqa: E731
    for argnums in (2, 1):
        np.testing.assert_allclose(np.asarray(jax.grad(loss(fast), argnums)(f, h0, d)),
                                   np.asarray(jax.grad(loss(plain), argnums)(f, h0, d)), rtol=0, atol=1e-12)
    gp = jax.grad(loss(fast), 0)(f, h0, d).params
    wp = jax.grad(loss(plain), 0)(f, h0, d).params
    for a, b in zip(jax.tree_util.tree_leaves(gp), jax.tree_util.tree_leaves(wp)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=0, atol=1e-12)

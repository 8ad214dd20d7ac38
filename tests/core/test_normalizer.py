"""The package's one normalisation, by hand: (x − mean) / std and back, as a pytree jit and grad go through."""

import jax
import jax.numpy as jnp
import numpy as np

from jaxcontact.core.normalizer import Normalizer


def test_normalize_and_back_by_hand():
    n = Normalizer(jnp.array([1.0, -2.0]), jnp.array([2.0, 0.5]))
    np.testing.assert_allclose(n.normalize(jnp.array([[3.0, -1.0], [1.0, -2.0]])), [[1.0, 2.0], [0.0, 0.0]])
    np.testing.assert_allclose(n.denormalize(jnp.array([1.0, 2.0])), [3.0, -1.0])
    assert len(jax.tree_util.tree_leaves(n)) == 2  # mean and std are leaves, traced under jit
    f = jax.jit(lambda norm, x: norm.normalize(x).sum())
    assert float(f(n, jnp.array([5.0, 0.0]))) == 2.0 + 4.0
    g = jax.grad(lambda norm: norm.denormalize(jnp.array([1.0, 1.0])).sum())(n)  # d/d mean = 1, d/d std = x
    np.testing.assert_allclose(g.mean, [1.0, 1.0])
    np.testing.assert_allclose(g.std, [1.0, 1.0])


def test_the_models_normalise_through_it():
    """The bundled manifold's normaliser holds its own statistics (the two directions are one class's)."""
    import jaxcontact as jc

    m = jc.load_manifold()
    np.testing.assert_array_equal(m.feature_norm.mean, m.feature_mean)
    np.testing.assert_array_equal(m.feature_norm.std, m.feature_std)
    x = np.asarray(m.feature_mean) + 2.0 * np.asarray(m.feature_std)
    np.testing.assert_allclose(m.feature_norm.normalize(x), 2.0, atol=1e-3)  # float32: mean ≫ std in places

"""The manifold's pure functions with a loaded bundled model as an argument: jit, vmap, layouts, and clip
functions that compile once per shape (grad through decode and reconstruction: the README example, run by
tests/test_readme.py)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS, count_compiles, tree_allclose

import jaxcontact as jc
from jaxcontact import manifold


@pytest.fixture(scope="module")
def model():
    return jc.load_manifold()


@pytest.fixture(scope="module")
def walk():
    return jc.encode_motion(jc.load_bvh(CLIPS / "dataset-2_walk_normal_001.bvh.gz"))


def test_decode_jits_with_the_model_as_an_argument(model, walk):
    """Compiled, as research code calls them (op-by-op dispatch of the same functions takes seconds here)."""
    x, h = walk.features[:64], walk.hip[:64]
    J = model.num_joints
    enc, dec = jax.jit(manifold.encode), jax.jit(manifold.decode)
    mu, logvar = enc(model, x.reshape(64, 12 * J), h)  # the flat 12·J layout
    assert mu.shape == logvar.shape == model.latent_shape(64)
    tree_allclose(enc(model, x, h), (mu, logvar), atol=1e-5)  # (T, J, 12) is accepted too
    y = dec(model, mu, h)
    assert y.shape == (64, 12 * J)
    # the posterior mean decodes back close to the clip (raw units: cm and unit vectors)
    err = np.abs(np.asarray(y).reshape(64, J, 12) - x)
    assert err[..., 0:3].mean() < 3.0 and err[..., 6:12].mean() < 0.1
    # the leaves are what jit traces: a model with other statistics is the same compiled function
    other = jax.tree_util.tree_map(lambda a: a, model)
    with count_compiles() as n:
        dec(other, mu, h)
    assert n[0] == 0
    # batched leading axes
    zb = jnp.stack([mu, mu * 0.5])
    hb = jnp.stack([h, h])
    tree_allclose(dec(model, zb, hb), jnp.stack([y, dec(model, mu * 0.5, h)]), atol=1e-4)
    with pytest.raises(ValueError, match=r"\(\.\.\., T, 252\) or \(\.\.\., T, 21, 12\)"):
        manifold.encode(model, x[..., :6], h)
    with pytest.raises(ValueError, match="the hip signal has 63 frames but the features have 64"):
        manifold.encode(model, x, h[:63])


def test_vmap_over_models_and_batches(model, walk):
    h = jnp.asarray(walk.hip[:64])
    z = jax.random.normal(jax.random.PRNGKey(0), (3,) + model.latent_shape(64))
    got = jax.jit(jax.vmap(manifold.decode, in_axes=(None, 0, None)))(model, z, h)
    tree_allclose(got, jax.jit(manifold.decode)(model, z, jnp.broadcast_to(h, (3, 64, 3))), atol=1e-4)


def test_clip_functions_compile_once_per_shape(model, walk):
    feats, hip = walk.features, walk.hip
    manifold.project_clip(model, feats, hip)  # whatever compiles for this shape
    manifold.sample_clip(model, hip, 2, jax.random.PRNGKey(0))
    again = (feats + 0.0, hip + 0.0)
    with count_compiles() as n:
        a = manifold.project_clip(model, *again)
        b = manifold.sample_clip(model, hip, 2, jax.random.PRNGKey(1))
    assert n[0] == 0, f"{n[0]} compilations on the second call"
    assert a.shape == (walk.num_frames, 12 * model.num_joints) and b.shape == (2,) + a.shape
    # a clip of another length reuses the same window function (windows have the training length)
    with count_compiles() as n:
        manifold.project_clip(model, feats[:150], hip[:150])
    assert n[0] == 0
    # called eagerly, project (encode and decode inside it) is one program per shape, not op by op
    with count_compiles() as n:
        manifold.project(model, feats[:37], hip[:37])
    assert n[0] <= 1, f"{n[0]} compilations"
    # the counter sees a function built anew on every call (as project_clip once did)
    with count_compiles() as n:
        for _ in range(2):
            jax.jit(lambda a, b: manifold.project(model, a, b))(feats[:64], hip[:64])
    assert n[0] >= 2


def test_project_clip_cross_fades_windows_exactly(model, walk):
    """Frames covered by one window are that window's projection; overlaps are ramp-weighted mixes."""
    feats, hip = walk.features[:96], walk.hip[:96]
    out = manifold.project_clip(model, feats, hip)
    w0 = np.asarray(manifold.project(model, feats[:64], hip[:64]))
    w1 = np.asarray(manifold.project(model, feats[32:96], hip[32:96]))
    np.testing.assert_allclose(out[:32], w0[:32], atol=1e-4)
    np.testing.assert_allclose(out[64:], w1[32:], atol=1e-4)
    t = 50  # in both windows: weights min(t+1, 64-t) and min(t-31, 96-t)
    a, b = min(t + 1, 64 - t), min(t - 32 + 1, 96 - t)
    np.testing.assert_allclose(out[t], (a * w0[t] + b * w1[t - 32]) / (a + b), atol=1e-4)


def test_animation_features_reencode_the_animation_not_the_decoded_features(model, walk):
    """Exact features (the BVH's own, encoded by the data pipeline) come back from their animation at any
    drift gain; features whose velocities and orientations say "stand still" give an animation that stands
    still, whatever their positions say (k = 0 integrates the velocities only)."""
    from jaxcontact.manifold.model import animation_features

    f, h = np.asarray(walk.features), np.asarray(walk.hip)
    for k in (0.0, 0.05):
        got = np.asarray(animation_features(model, f, h, rules=jc.InferenceRules(drift_gain=k)))
        err = np.abs(got - f)
        assert err[..., 0:3].max() < 2e-3 and err[..., 3:6].max() < 2e-3 and err[..., 6:].max() < 2e-4, (k, err.max())
    still = f.copy()
    still[..., 3:6] = 0.0
    still[..., 6:12] = still[:1, :, 6:12]
    got = np.asarray(animation_features(model, still, np.zeros_like(h), rules=jc.InferenceRules()))
    assert np.abs(got[..., 3:6]).max() < 1e-3  # the animation's own velocities
    assert np.abs(got[..., 0:3] - got[:1, :, 0:3]).max() < 1e-3  # one pose throughout
    assert np.abs(still[..., 0:3] - still[:1, :, 0:3]).max() > 10.0  # though the decoded positions walk
    # the whole encoding: the hip signal re-estimated from the animated body is the BVH's own (a whole clip,
    # as the data pipeline encodes it; the animation starts at the origin, so positions are not compared)
    from jaxcontact.manifold.model import animation_encoding

    enc = animation_encoding(model, f, h, rules=jc.InferenceRules(drift_gain=0.05))
    assert np.abs(np.asarray(enc.features) - np.asarray(animation_features(model, f, h, rules=jc.InferenceRules(drift_gain=0.05)))).max() == 0.0
    assert np.abs(np.asarray(enc.hip) - h).max() < 1e-3 and np.abs(h).max() > 1.0

"""The CVAE manifold: shapes, variants, KL, training smoke run, round trip, storage."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import CLIPS, fresh_params

from jaxcontact.manifold.configs import CONFIGS
from jaxcontact.nn.manifold import Manifold, kl_divergence


def tiny(variant="sequence"):
    return dataclasses.replace(CONFIGS["tiny"].model, variant=variant)


def test_kl_by_hand():
    mu = jnp.array([1.0, 0.0, -2.0])
    logvar = jnp.array([0.0, np.log(4.0), np.log(0.25)])
    expect = [0.5, 0.5 * (4 - 1 - np.log(4.0)), 0.5 * (4 + 0.25 - 1 - np.log(0.25))]
    np.testing.assert_allclose(kl_divergence(mu, logvar), expect, rtol=1e-6)
    assert float(kl_divergence(jnp.zeros(2), jnp.zeros(2)).sum()) == 0.0


@pytest.mark.parametrize("reduction", ["mean", "sum"])
def test_loss_reduces_the_kl_as_configured(reduction):
    from jaxcontact.manifold import manifold_loss

    cfg = dataclasses.replace(CONFIGS["tiny"].model, beta=0.5, kl_reduction=reduction)
    net = Manifold(cfg, 24)
    x, h = jax.random.normal(jax.random.PRNGKey(1), (3, 10, 24)), jnp.ones((3, 10, 3))
    params = fresh_params(jax.eval_shape(lambda: net.init({"params": jax.random.PRNGKey(0)}, x, h)["params"]))
    loss, aux = jax.jit(manifold_loss(net, cfg))(params, {"x": x, "h": h}, jax.random.PRNGKey(2))
    mu, logvar = (np.asarray(a, np.float64) for a in net.apply({"params": params}, x, h, method=Manifold.encode))
    kl = 0.5 * (mu**2 + np.exp(logvar) - 1.0 - logvar)  # (3, 2, 32) by hand
    np.testing.assert_allclose(aux["kl"], kl.mean(), rtol=1e-5)
    penalty = kl.mean() if reduction == "mean" else kl.sum(axis=(1, 2)).mean()
    # the reconstruction term computed apart: the same reparameterised z (the loss splits its key into the
    # z key and the dropout key), decoded, and the smooth-L1 (δ = 1) written out in float64
    k_z, _ = jax.random.split(jax.random.PRNGKey(2))
    z = mu + np.exp(0.5 * logvar) * np.asarray(jax.random.normal(k_z, mu.shape), np.float64)
    y = np.asarray(net.apply({"params": params}, jnp.asarray(z, jnp.float32), h, method=Manifold.decode), np.float64)
    d = np.abs(y - np.asarray(x, np.float64))
    rec = np.mean(np.where(d < 1.0, 0.5 * d * d, d - 0.5))
    np.testing.assert_allclose(aux["reconstruction"], rec, rtol=1e-5)
    np.testing.assert_allclose(loss, rec + 0.5 * penalty, rtol=1e-5)


def test_integrated_velocity_error_against_a_float64_loop():
    """The drift of velocity-based reconstruction, placed frame by frame with scipy rotations in float64:
    joint j at frame t sits at R(0) p_j(0) + Σ_{s<t} R(s) v_j(s), R the heading integrated from the hip."""
    from scipy.spatial.transform import Rotation

    from jaxcontact.manifold import integrated_velocity_error

    rng = np.random.default_rng(3)
    B, T, J = 2, 7, 3
    mean = rng.normal(size=(J, 12))
    std = np.repeat(rng.uniform(0.5, 3.0, size=(J, 4)), 3, axis=1)  # pooled per 3-vector, as the stats are
    hip_std = np.array([2.0, 2.0, 0.1])
    x, y = rng.normal(size=(2, B, T, 12 * J))
    h = rng.normal(size=(B, T, 3))
    got = np.asarray(integrated_velocity_error(*(jnp.asarray(a, jnp.float32) for a in (y, x, h)), mean, std, hip_std))

    def place(feat, hip):
        f = feat.reshape(T, J, 12) * std + mean
        yaw = np.concatenate([[0.0], np.cumsum(hip[:-1, 2] * hip_std[2])])
        R = [Rotation.from_rotvec([0.0, a, 0.0]) for a in yaw]
        out = [R[0].apply(f[0, :, 0:3])]
        for t in range(1, T):
            out.append(out[-1] + R[t - 1].apply(f[t - 1, :, 3:6]))
        return np.stack(out)

    for b in range(B):
        expect = (place(y[b], h[b]) - place(x[b], h[b])) / std[:, 0:3]
        np.testing.assert_allclose(got[b], expect, atol=2e-4)
    # exact features give no drift; a bias of 0.3 cm/frame on one vertical velocity grows as 0.3·t
    np.testing.assert_allclose(integrated_velocity_error(jnp.asarray(x, jnp.float32), jnp.asarray(x, jnp.float32),
                                                         jnp.asarray(h, jnp.float32), mean, std, hip_std), 0.0, atol=1e-6)
    bias = np.zeros((J, 12))
    bias[1, 4] = 0.3 / std[1, 4]
    d = np.asarray(integrated_velocity_error(jnp.asarray(x + bias.reshape(-1), jnp.float32), jnp.asarray(x, jnp.float32),
                                             jnp.asarray(h, jnp.float32), mean, std, hip_std))
    np.testing.assert_allclose(d[0, :, 1, 1] * std[1, 1], 0.3 * np.arange(T), atol=1e-5)
    assert np.abs(np.delete(d[0].reshape(T, -1), 4, axis=1)).max() < 1e-5


def test_foot_contact_error_by_hand():
    """Two joints, one of them a foot; the data's foot is still (|v|² < ε_v = 1) at frames 0 and 2 only."""
    from jaxcontact.manifold import foot_contact_error

    J, T = 2, 3
    mean, std = np.zeros((J, 12)), np.full((J, 12), 2.0)
    data = np.zeros((1, T, J, 12))
    data[0, :, 1, 3:6] = [[0.5, 0.0, 0.5], [1.0, 0.5, 0.0], [0.0, 0.0, 0.9]]  # |v|² 0.5, 1.25, 0.81 cm²
    data[0, :, 0, 3:6] = 0.1  # not a foot: ignored
    pred = np.zeros((1, T, J, 12))
    pred[0, :, 1, 3:6] = [[2.0, 0.0, 0.0], [4.0, 4.0, 4.0], [0.0, 2.0, 2.0]]  # cm per frame
    pred[0, :, 0, 3:6] = 9.0
    norm = lambda a: jnp.asarray((a - mean) / std, jnp.float32).reshape(1, T, 12 * J)
    got = float(foot_contact_error(norm(pred), norm(data), mean, std, (1,), 1.0))
    # frames 0 and 2 count: Σ (v/σ)² / 3 = (1 + 0 + 0) / 3 and (0 + 1 + 1) / 3; mean over 3 frames × 1 foot
    np.testing.assert_allclose(got, (1 / 3 + 2 / 3) / 3, rtol=1e-6)


def test_loss_adds_the_weighted_integrated_velocity_term():
    from jaxcontact.manifold import manifold_loss

    cfg = dataclasses.replace(CONFIGS["tiny"].model, velocity_integral_weight=0.7, foot_contact_weight=0.3)
    J = 2
    net = Manifold(cfg, 12 * J)
    x, h = jax.random.normal(jax.random.PRNGKey(1), (3, 10, 12 * J)), 0.1 * jnp.ones((3, 10, 3))
    params = fresh_params(jax.eval_shape(lambda: net.init({"params": jax.random.PRNGKey(0)}, x, h)["params"]))
    stats = (np.zeros((J, 12)), np.full((J, 12), 2.0), np.ones(3))
    with pytest.raises(ValueError, match="normalisation stats"):
        manifold_loss(net, cfg)
    with pytest.raises(ValueError, match="the foot joints and eps_v"):
        manifold_loss(net, cfg, stats)
    loss, aux = jax.jit(manifold_loss(net, cfg, stats, (1,), 4.0))(params, {"x": x, "h": h}, jax.random.PRNGKey(2))
    plain = dataclasses.replace(cfg, velocity_integral_weight=0.0, foot_contact_weight=0.0)
    base, _ = jax.jit(manifold_loss(net, plain))(params, {"x": x, "h": h}, jax.random.PRNGKey(2))
    np.testing.assert_allclose(loss, base + 0.7 * aux["velocity_drift"] + 0.3 * aux["foot_contact"], rtol=1e-5)
    assert float(aux["velocity_drift"]) > 0 and float(aux["foot_contact"]) > 0


def test_velocity_self_drift_against_a_float64_loop_and_a_real_clip():
    """Decoded at x_t + R(t) p_j(t), reconstructed at x_0 + R(0) p_j(0) + Σ_{s<t} R(s) v_j(s): the root path
    x_t and heading R(t) integrated from the hip frame by frame with scipy rotations in float64."""
    from scipy.spatial.transform import Rotation

    from jaxcontact import load_bvh
    from jaxcontact.manifold import velocity_self_drift
    from jaxcontact.representation.clip import encode_motion

    rng = np.random.default_rng(5)
    B, T, J = 2, 6, 3
    mean = rng.normal(size=(J, 12))
    std = np.repeat(rng.uniform(0.5, 3.0, size=(J, 4)), 3, axis=1)
    hip_std = np.array([2.0, 2.0, 0.1])
    y = rng.normal(size=(B, T, 12 * J))
    h = rng.normal(size=(B, T, 3))
    drift = jax.jit(velocity_self_drift)  # compiled: op by op it takes seconds
    got = np.asarray(drift(jnp.asarray(y, jnp.float32), jnp.asarray(h, jnp.float32), mean, std, hip_std))
    for b in range(B):
        f = y[b].reshape(T, J, 12) * std + mean
        hb = h[b] * hip_std
        yaw, root = [0.0], [np.zeros(3)]
        for t in range(1, T):
            root.append(root[-1] + Rotation.from_rotvec([0.0, yaw[-1], 0.0]).apply([hb[t - 1, 0], 0.0, hb[t - 1, 1]]))
            yaw.append(yaw[-1] + hb[t - 1, 2])
        R = [Rotation.from_rotvec([0.0, a, 0.0]) for a in yaw]
        decoded = np.stack([root[t] + R[t].apply(f[t, :, 0:3]) for t in range(T)])
        placed = [decoded[0]]
        for t in range(1, T):
            placed.append(placed[-1] + R[t - 1].apply(f[t - 1, :, 3:6]))
        np.testing.assert_allclose(got[b], (np.stack(placed) - decoded) / std[:, 0:3], atol=2e-4)
    # the features of real motion (a bundled BVH walk) are consistent: no drift over 64 frames
    clip = encode_motion(load_bvh(CLIPS / "dataset-1_walk_normal_001.bvh.gz"))
    feats, hip = np.asarray(clip.encoded.features)[:64], np.asarray(clip.encoded.hip)[:64]
    J = feats.shape[1]
    mean, std, hip_std = np.zeros((J, 12)), np.full((J, 12), 10.0), np.ones(3)
    d = np.asarray(drift(jnp.asarray(feats.reshape(1, 64, -1) / 10.0, jnp.float32),
                         jnp.asarray(hip[None], jnp.float32), mean, std, hip_std))
    assert np.abs(d * 10.0).max() < 1e-2  # cm


def test_prior_rows_get_only_the_self_drift_and_foot_terms():
    from jaxcontact.manifold import manifold_loss

    with pytest.raises(ValueError, match="prior_fraction"):
        dataclasses.replace(CONFIGS["tiny"].model, prior_fraction=1.0)
    cfg = dataclasses.replace(CONFIGS["tiny"].model, velocity_integral_weight=0.7, foot_contact_weight=0.3, prior_fraction=0.25)
    J = 2
    net = Manifold(cfg, 12 * J)
    x, h = jax.random.normal(jax.random.PRNGKey(1), (4, 10, 12 * J)), 0.1 * jnp.ones((4, 10, 3))
    params = fresh_params(jax.eval_shape(lambda: net.init({"params": jax.random.PRNGKey(0)}, x, h)["params"]))
    stats = (np.zeros((J, 12)), np.full((J, 12), 2.0), np.ones(3))
    fn = jax.jit(manifold_loss(net, cfg, stats, (1,), 4.0))  # compiled once, called four times
    loss, aux = fn(params, {"x": x, "h": h}, jax.random.PRNGKey(2))
    # one row of four is decoded from the prior: the reconstruction and KL see the other three only
    x2 = x.at[3].set(0.0)  # row 3's data: still everywhere
    _, aux2 = fn(params, {"x": x2, "h": h}, jax.random.PRNGKey(2))
    for k in ("reconstruction", "kl", "velocity_drift", "prior_self_drift"):
        np.testing.assert_allclose(aux2[k], aux[k], rtol=1e-6)
    assert float(aux2["foot_contact"]) != float(aux["foot_contact"])  # the data's still frames of row 3 count
    x3 = x.at[0].set(-x[0])
    _, aux3 = fn(params, {"x": x3, "h": h}, jax.random.PRNGKey(2))
    assert float(aux3["reconstruction"]) != float(aux["reconstruction"])
    np.testing.assert_allclose(loss, aux["reconstruction"] + cfg.beta * aux["kl"] + 0.7 * aux["velocity_drift"]
                               + 0.3 * aux["foot_contact"], rtol=1e-5)
    most = manifold_loss(net, dataclasses.replace(cfg, prior_fraction=0.75), stats, (1,), 4.0)
    with pytest.raises(ValueError, match="no posterior rows"):  # round(0.75 · 2) = 2 of 2 rows
        most(params, {"x": x[:2], "h": h[:2]}, jax.random.PRNGKey(2))
    g = jax.jit(jax.grad(lambda p: fn(p, {"x": x, "h": h}, jax.random.PRNGKey(2))[0]))(params)
    assert all(bool(jnp.all(jnp.isfinite(a))) for a in jax.tree_util.tree_leaves(g))

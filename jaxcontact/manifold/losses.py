"""The manifold's training loss: β-VAE (smooth-L1 reconstruction + β·KL, the paper's) and the optional
terms that serve the small ``cpu`` model (0 in the paper's configuration): the integrated-velocity drift,
the self-drift of prior rows and the foot-contact term."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..core import rotations as rot
from ..nn.manifold import Manifold, ManifoldConfig, kl_divergence, reparameterize
from ..representation.features import integrate_hip

__all__ = ["smooth_l1", "integrated_velocity_error", "velocity_placement", "velocity_self_drift",
           "foot_contact_error", "manifold_loss"]


def smooth_l1(x, delta):
    """Element-wise smooth-L1 (Huber divided by δ): ½x²/δ below δ, |x| − ½δ above."""
    a = jnp.abs(x)
    return jnp.where(a < delta, 0.5 * a * a / delta, a - 0.5 * delta)


def integrated_velocity_error(pred, target, hip, feature_mean, feature_std, hip_std):
    """The drift that velocity-based reconstruction of ``pred`` accumulates against ``target``.

    ``pred``, ``target``: normalised features ``(B, T, 12·J)``; ``hip``: the normalised hip ``(B, T, 3)``
    both share. Velocity-based reconstruction places joint j at frame t at
    ``R(0) p_j(0) + Σ_{s<t} R(s) v_j(s)`` (plus the root, the same for both), with R(s) the heading that
    integrating the hip gives; the difference of the two placements is returned ``(B, T, J, 3)`` in
    units of each joint's position std (world axes of the window's first frame).
    """
    mean = jnp.asarray(feature_mean)
    std = jnp.asarray(feature_std)
    J = mean.shape[0]
    B, T = pred.shape[:2]
    err = (pred - target).reshape(B, T, J, 12) * std  # physical units; the mean cancels
    _, yaw = integrate_hip(hip * jnp.asarray(hip_std))
    return velocity_placement(err, rot.from_yaw(yaw)[..., None, :]) / std[:, 0:3]


def velocity_placement(f, ry):
    """``R(0) p_j(0) + Σ_{s<t} R(s) v_j(s)`` for physical features ``f`` ``(B, T, J, 12)`` and headings
    ``ry`` ``(B, T, 1, 4)``: where velocity-based reconstruction places each joint, before the root."""
    first = rot.rotate(ry[:, :1], f[:, :1, :, 0:3])  # (B, 1, J, 3)
    steps = rot.rotate(ry[:, :-1], f[:, :-1, :, 3:6])  # (B, T-1, J, 3)
    return first + jnp.concatenate([jnp.zeros_like(first), jnp.cumsum(steps, axis=1)], axis=1)


def velocity_self_drift(pred, hip, feature_mean, feature_std, hip_std):
    """How far velocity-based reconstruction of ``pred`` ends from ``pred``'s own decoded positions.

    ``pred``: normalised features ``(B, T, 12·J)``; ``hip``: the normalised hip ``(B, T, 3)`` it was
    decoded with. With x_t and R(t) the root position and heading that integrating the hip gives,
    joint j is decoded at ``x_t + R(t) p_j(t)`` and reconstructed at ``x_0 + R(0) p_j(0) + Σ_{s<t} R(s)
    v_j(s)``; the second minus the first is returned ``(B, T, J, 3)`` in units of each joint's position
    std (world axes of the window's first frame; 0 at frame 0 and for features of real motion).
    """
    mean = jnp.asarray(feature_mean)
    std = jnp.asarray(feature_std)
    J = mean.shape[0]
    B, T = pred.shape[:2]
    f = pred.reshape(B, T, J, 12) * std + mean  # physical units
    root, yaw = integrate_hip(hip * jnp.asarray(hip_std))
    ry = rot.from_yaw(yaw)[..., None, :]  # (B, T, 1, 4)
    decoded = root[:, :, None, :] + rot.rotate(ry, f[..., 0:3])  # (B, T, J, 3)
    placed = root[:, :1, None, :] + velocity_placement(f, ry)
    return (placed - decoded) / std[:, 0:3]


def foot_contact_error(pred, target, feature_mean, feature_std, feet, eps_v):
    """Mean over batch, frames and the ``feet`` joints of ``mask · Σ_xyz (v̂ / σ)²`` / 3, with v̂ the
    decoded velocity (features 3:6) of each foot joint, σ its std, and ``mask`` the frames where the
    data's same joint moves less than ``eps_v`` (squared cm per frame, the contact rule's limit).
    ``pred``, ``target``: normalised features ``(B, T, 12·J)``."""
    mean = jnp.asarray(feature_mean)
    std = jnp.asarray(feature_std)
    J = mean.shape[0]
    B, T = pred.shape[:2]
    f = jnp.asarray(feet)
    vd = (target.reshape(B, T, J, 12)[..., f, 3:6] * std[f, 3:6]) + mean[f, 3:6]
    still = jnp.sum(vd * vd, axis=-1) < eps_v  # (B, T, F)
    vp = (pred.reshape(B, T, J, 12)[..., f, 3:6] * std[f, 3:6] + mean[f, 3:6]) / std[f, 3:6]
    return jnp.mean(still * jnp.mean(vp * vp, axis=-1))


def manifold_loss(net: Manifold, cfg: ManifoldConfig, stats=None, feet=None, eps_v=None):
    """β-VAE loss on normalised arrays: mean smooth-L1 reconstruction + β · KL, the KL reduced as
    ``cfg.kl_reduction`` says (mean over all latent elements, or summed per example and averaged), plus
    ``cfg.velocity_integral_weight`` × the mean smooth-L1 of :func:`integrated_velocity_error`.

    ``stats``: ``(feature_mean (J, 12), feature_std (J, 12), hip_std (3,))``, needed for the
    integrated-velocity term (reported as ``velocity_drift``); ``feet`` (foot joint indices) and
    ``eps_v`` with them for the foot-contact term (:func:`foot_contact_error`, ``cfg.foot_contact_weight``,
    reported as ``foot_contact``). A term with weight 0 is not computed.

    With ``cfg.prior_fraction`` > 0 the last ``round(prior_fraction · B)`` rows of the batch are decoded
    from z ~ N(0, I) with their own hip: they are left out of the reconstruction and KL terms, their
    drift term is :func:`velocity_self_drift` (the batch's drift is the row-weighted mean of both, and
    ``prior_self_drift`` reports theirs), and the foot-contact term covers all rows.
    """
    if cfg.velocity_integral_weight > 0 and stats is None:
        raise ValueError("velocity_integral_weight > 0 needs the normalisation stats (feature mean, std, hip std)")
    if cfg.foot_contact_weight > 0 and (stats is None or feet is None or eps_v is None):
        raise ValueError("foot_contact_weight > 0 needs the normalisation stats, the foot joints and eps_v")

    def loss_fn(params, batch, rng):
        x, h = batch["x"], batch["h"]
        B = x.shape[0]
        n_prior = int(round(cfg.prior_fraction * B))  # static: the batch shape is
        if n_prior >= B:
            raise ValueError(f"prior_fraction {cfg.prior_fraction} leaves no posterior rows in a batch of {B}")
        # without prior rows the keys are those of the runs recorded before prior rows existed
        k_z, k_drop, k_prior = jax.random.split(rng, 3) if n_prior else (*jax.random.split(rng), None)
        n_post = B - n_prior
        xp = x[:n_post]
        mu, logvar = net.apply({"params": params}, xp, h[:n_post], deterministic=False, rngs={"dropout": k_drop},
                               method=Manifold.encode)
        z = reparameterize(k_z, mu, logvar)
        if n_prior:
            z = jnp.concatenate([z, jax.random.normal(k_prior, (n_prior,) + z.shape[1:], z.dtype)], axis=0)
        y = net.apply({"params": params}, z, h, deterministic=False, rngs={"dropout": k_drop}, method=Manifold.decode)
        yp = y[:n_post]
        rec = jnp.mean(smooth_l1(yp - xp, cfg.smooth_l1_delta))
        kl_el = kl_divergence(mu, logvar)
        kl = jnp.mean(kl_el)
        penalty = kl if cfg.kl_reduction == "mean" else jnp.mean(jnp.sum(kl_el.reshape(len(kl_el), -1), axis=-1))
        loss = rec + cfg.beta * penalty
        aux = {"reconstruction": rec, "kl": kl}
        if cfg.velocity_integral_weight > 0:
            drift = jnp.mean(smooth_l1(integrated_velocity_error(yp, xp, h[:n_post], *stats), cfg.smooth_l1_delta))
            if n_prior:  # prior rows have no data to drift from: their own decoded positions instead
                own = jnp.mean(smooth_l1(velocity_self_drift(y[n_post:], h[n_post:], *stats), cfg.smooth_l1_delta))
                aux["prior_self_drift"] = own
                drift = (n_post * drift + n_prior * own) / B
            loss = loss + cfg.velocity_integral_weight * drift
            aux["velocity_drift"] = drift
        if cfg.foot_contact_weight > 0:
            fc = foot_contact_error(y, x, stats[0], stats[1], feet, eps_v)
            loss = loss + cfg.foot_contact_weight * fc
            aux["foot_contact"] = fc
        return loss, aux

    return loss_fn

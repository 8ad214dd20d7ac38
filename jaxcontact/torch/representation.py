"""The representation functions the manifold's losses need, in torch (twins of :mod:`jaxcontact.manifold.losses`;
``integrate_hip`` is the JAX side's own, :func:`jaxcontact.representation.features.integrate_hip`, which runs on
torch tensors)."""

from __future__ import annotations

import torch

from ..nn.manifold import ManifoldConfig
from ..representation.features import integrate_hip

__all__ = ["rotate_yaw", "integrate_hip", "velocity_placement", "smooth_l1", "manifold_loss"]


def rotate_yaw(theta, v):
    """Rotate vectors ``v (..., 3)`` about +Y by ``theta (...)`` radians."""
    c, s = torch.cos(theta), torch.sin(theta)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return torch.stack([c * x + s * z, y, -s * x + c * z], dim=-1)


def velocity_placement(f, yaw):
    """``R(0) p_j(0) + Σ_{s<t} R(s) v_j(s)`` for physical features ``f (B, T, J, 12)`` and headings
    ``yaw (B, T)``: where velocity-based reconstruction places each joint, before the root."""
    first = rotate_yaw(yaw[:, :1, None], f[:, :1, :, 0:3])
    steps = rotate_yaw(yaw[:, :-1, None], f[:, :-1, :, 3:6])
    return first + torch.cat([torch.zeros_like(first), torch.cumsum(steps, dim=1)], dim=1)


def smooth_l1(x, delta):
    a = torch.abs(x)
    return torch.where(a < delta, 0.5 * a * a / delta, a - 0.5 * delta)


def manifold_loss(net, cfg: ManifoldConfig, x, h, eps, stats=None, feet=None, eps_v=None):
    """The manifold's β-VAE loss (with its optional integrated-velocity and foot-contact terms), as
    :func:`jaxcontact.manifold.losses.manifold_loss` computes it, on normalised ``x (B, T, 12·J)`` and
    ``h (B, T, 3)``, with the reparameterisation noise ``eps`` given (so both frameworks can use the same).
    ``stats``: ``(feature_mean (J, 12), feature_std (J, 12), hip_std (3,))`` tensors. Returns ``(loss, aux)``."""
    if cfg.prior_fraction:
        raise NotImplementedError("the torch twin's loss covers prior_fraction 0")
    mu, logvar = net.encode(x, h)
    z = mu + torch.exp(0.5 * logvar) * eps
    y = net.decode(z, h)
    rec = torch.mean(smooth_l1(y - x, cfg.smooth_l1_delta))
    kl_el = 0.5 * (mu**2 + torch.exp(logvar) - 1.0 - logvar)
    kl = torch.mean(kl_el)
    penalty = kl if cfg.kl_reduction == "mean" else torch.mean(kl_el.reshape(len(kl_el), -1).sum(-1))
    loss = rec + cfg.beta * penalty
    aux = {"reconstruction": rec, "kl": kl}
    B, T = x.shape[:2]
    if cfg.velocity_integral_weight > 0:
        mean, std, hip_std = stats
        J = mean.shape[0]
        err = (y - x).reshape(B, T, J, 12) * std
        _, yaw = integrate_hip(h * hip_std)
        drift = torch.mean(smooth_l1(velocity_placement(err, yaw) / std[:, 0:3], cfg.smooth_l1_delta))
        loss = loss + cfg.velocity_integral_weight * drift
        aux["velocity_drift"] = drift
    if cfg.foot_contact_weight > 0:
        mean, std, _ = stats
        J = mean.shape[0]
        f = list(feet)
        vd = x.reshape(B, T, J, 12)[..., f, 3:6] * std[f, 3:6] + mean[f, 3:6]
        still = (torch.sum(vd * vd, dim=-1) < eps_v).to(x.dtype)
        vp = (y.reshape(B, T, J, 12)[..., f, 3:6] * std[f, 3:6] + mean[f, 3:6]) / std[f, 3:6]
        fc = torch.mean(still * torch.mean(vp * vp, dim=-1))
        loss = loss + cfg.foot_contact_weight * fc
        aux["foot_contact"] = fc
    return loss, aux

"""The reconstruction of an animation from the 12·J features and the hip signal, in torch: the twin of
:func:`jaxcontact.representation.reconstruct.decode` (its three modes and the velocity mode's drift gain) and
of the quaternion, FK and bone-length functions it needs, so that a torch user can compare joint positions,
not only features, with the JAX side.

    from jaxcontact.torch import animation_module
    animate = animation_module(jaxcontact.load_manifold())      # the manifold's skeleton, mode and drift gain
    local_rotations, root, positions = animate(features, hip)  # (B, T, J, 12), (B, T, 3): physical, in cm

Quaternions are ``(w, x, y, z)``, y is up, as in :mod:`jaxcontact.core.rotations`.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ..core.skeleton import tree_levels
from ..core.rules import InferenceRules
from .representation import integrate_hip

__all__ = ["Animation", "animation_module", "decode", "forward_kinematics", "global_to_local", "correct_bone_lengths",
           "quat_mul", "quat_rotate", "quat_from_2axis", "quat_between", "unroll"]


# ------------------------------------------------------------------------------ quaternions


def _normalize(v):
    """The last axis scaled to unit length; a zero vector stays zero (``rotations.normalize``)."""
    sq = torch.sum(v * v, dim=-1, keepdim=True)
    ok = sq > 0
    return torch.where(ok, v / torch.sqrt(torch.where(ok, sq, torch.ones_like(sq))), torch.zeros_like(v))


def _cross(a, b):
    a, b = torch.broadcast_tensors(a, b)
    return torch.linalg.cross(a, b, dim=-1)


def quat_mul(a, b):
    """Hamilton product ``a ⊗ b`` (rotate by ``b`` first). Broadcasts."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                        aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], dim=-1)


def _conj(q):
    return q * q.new_tensor([1.0, -1.0, -1.0, -1.0])


def quat_rotate(q, v):
    """Vectors ``v (..., 3)`` rotated by unit quaternions ``q (..., 4)``. Broadcasts."""
    shape = torch.broadcast_shapes(q.shape[:-1], v.shape[:-1])
    q, v = q.expand(shape + (4,)), v.expand(shape + (3,))
    w, u = q[..., :1], q[..., 1:]
    t = 2 * _cross(u, v)
    return v + w * t + _cross(u, t)


def _from_yaw(theta):
    zero = torch.zeros_like(theta)
    return torch.stack([torch.cos(theta / 2), zero, torch.sin(theta / 2), zero], dim=-1)


def _from_matrix(m):
    """Rotation matrix ``(..., 3, 3)`` → unit quaternion with ``w >= 0`` (Shepperd's method, as
    ``rotations.from_matrix``)."""
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    t0, t1 = 1 + m00 + m11 + m22, 1 + m00 - m11 - m22
    t2, t3 = 1 - m00 + m11 - m22, 1 - m00 - m11 + m22
    cands = torch.stack([torch.stack([t0, m21 - m12, m02 - m20, m10 - m01], dim=-1),
                         torch.stack([m21 - m12, t1, m01 + m10, m02 + m20], dim=-1),
                         torch.stack([m02 - m20, m01 + m10, t2, m12 + m21], dim=-1),
                         torch.stack([m10 - m01, m02 + m20, m12 + m21, t3], dim=-1)], dim=-2)
    ts = torch.stack([t0, t1, t2, t3], dim=-1)
    onehot = (torch.arange(4, device=m.device) == torch.argmax(ts, dim=-1, keepdim=True)).to(m.dtype)
    q = torch.sum(cands * onehot[..., :, None], dim=-2)
    t = torch.sum(ts * onehot, dim=-1)
    pos = t > 0
    root = torch.where(pos, torch.sqrt(torch.where(pos, t, torch.ones_like(t))), torch.zeros_like(t))
    q = q * (0.5 / root)[..., None]
    return torch.where(q[..., :1] < 0, -q, q)


def quat_from_2axis(f):
    """The 2-axis form ``(..., 6)`` (forward, then up) → unit quaternion, by Gram-Schmidt then Shepperd."""
    z = _normalize(f[..., :3])
    up = f[..., 3:]
    y = _normalize(up - torch.sum(up * z, dim=-1, keepdim=True) * z)
    return _from_matrix(torch.stack([_cross(y, z), y, z], dim=-1))


def quat_between(u, v):
    """The shortest rotation taking direction ``u`` to ``v`` ``(..., 3)``; zero vectors give the identity,
    opposite ones a half turn about an axis orthogonal to ``u`` (``rotations.between``)."""
    u, v = torch.broadcast_tensors(_normalize(u), _normalize(v))
    d = torch.sum(u * v, dim=-1, keepdim=True)
    c = _cross(u, v)
    ax = torch.abs(u)
    pick_x = (ax[..., 0:1] <= ax[..., 1:2]) & (ax[..., 0:1] <= ax[..., 2:3])
    pick_y = (~pick_x) & (ax[..., 1:2] <= ax[..., 2:3])
    e = torch.eye(3, dtype=u.dtype, device=u.device)
    basis = torch.where(pick_x, e[0], torch.where(pick_y, e[1], e[2]))
    ortho = _normalize(_cross(u, basis))
    zero_in = (torch.sum(u * u, dim=-1, keepdim=True) == 0) | (torch.sum(v * v, dim=-1, keepdim=True) == 0)
    anti = (d < -1 + 1e-7) & ~zero_in
    q = torch.cat([1 + d, c], dim=-1)
    q = torch.where(anti, torch.cat([torch.zeros_like(d), ortho], dim=-1), q)
    q = torch.where(zero_in, u.new_tensor([1.0, 0.0, 0.0, 0.0]), q)
    return _normalize(q)


def unroll(q, dim: int = 0):
    """Signs flipped along ``dim`` (time) so consecutive quaternions lie in one hemisphere; the first frame
    keeps its sign."""
    q = torch.movedim(q, dim, 0)
    d = torch.sum(q[1:] * q[:-1], dim=-1, keepdim=True)
    flips = torch.where(d < 0, -torch.ones_like(d), torch.ones_like(d))
    signs = torch.cat([torch.ones_like(flips[:1]), torch.cumprod(flips, dim=0)], dim=0)
    return torch.movedim(q * signs, 0, dim)


# ------------------------------------------------------------------------------ the skeleton


def forward_kinematics(parents, local_rotations, local_translations):
    """Local joint transforms ``(..., J, 4)``, ``(..., J, 3)`` → ``(global rotations, global positions)``,
    one level of the tree at a time (``jaxcontact.forward_kinematics``)."""
    shape = torch.broadcast_shapes(local_rotations.shape[:-2], local_translations.shape[:-2])
    q = local_rotations.expand(shape + local_rotations.shape[-2:])
    t = local_translations.expand(shape + local_translations.shape[-2:])
    if q.shape[-2] != len(parents) or t.shape[-2] != len(parents):
        raise ValueError(f"skeleton has {len(parents)} joints; rotations {tuple(q.shape)}, translations {tuple(t.shape)}")
    gq, gp = q.clone(), t.clone()
    for level in tree_levels(tuple(parents)):
        js, ps = list(level.joints), list(level.parents)
        pq = gq[..., ps, :]
        gp[..., js, :] = gp[..., ps, :] + quat_rotate(pq, t[..., js, :])
        gq[..., js, :] = quat_mul(pq, q[..., js, :])
    return gq, gp


def global_to_local(parents, global_rotations, global_positions):
    """The inverse of :func:`forward_kinematics`: ``(local rotations, local translations)``."""
    par = [max(p, 0) for p in parents]
    is_root = torch.tensor([p < 0 for p in parents], device=global_rotations.device)[:, None]
    pq = global_rotations[..., par, :]
    lq = torch.where(is_root, global_rotations, quat_mul(_conj(pq), global_rotations))
    lt = torch.where(is_root, global_positions, quat_rotate(_conj(pq), global_positions - global_positions[..., par, :]))
    return lq, lt


def correct_bone_lengths(positions, parents, lengths):
    """Supplement Eq. 1, root outwards: p_i ← p'_parent + b_i · normalise(p_i − p'_parent)."""
    p = positions.clone()
    for level in tree_levels(tuple(parents)):
        js, ps = list(level.joints), list(level.parents)
        p[..., js, :] = p[..., ps, :] + lengths[js, None] * _normalize(p[..., js, :] - p[..., ps, :])
    return p


# ------------------------------------------------------------------------------ the reconstruction


def _check_rules(rules) -> None:
    if not isinstance(rules, InferenceRules):
        raise TypeError(f"rules must be an InferenceRules, got {type(rules).__name__}")


def _pulled_path(world, steps, k: float):
    """p_0 = ŵ_0, p_{t+1} = (1 − k)(p_t + s_t) + k·ŵ_{t+1} for every frame at once: p_t = Σ_{i≤t} (1 − k)^{t−i} u_i
    with u_0 = ŵ_0 and u_i = (1 − k)·s_{i−1} + k·ŵ_i, one product with the decay matrix (its powers are at most 1)."""
    a = 1.0 - k
    T = world.shape[-3]
    u = torch.cat([world[..., :1, :, :], a * steps[..., :-1, :, :] + k * world[..., 1:, :, :]], dim=-3)
    frames = torch.arange(T, device=world.device, dtype=world.dtype)
    lag = frames[:, None] - frames[None, :]
    decay = torch.where(lag >= 0, torch.tensor(a, dtype=world.dtype, device=world.device) ** lag.clamp(min=0), 0.0)
    return torch.einsum("ti,...ijc->...tjc", decay, u)


def decode(features, hip, offsets, start_pos=None, start_yaw=None, *, parents, main_child,
           rules: InferenceRules = InferenceRules()):
    """Physical features ``(..., T, J, 12)`` and hip ``(..., T, 3)`` → ``(local rotations (..., T, J, 4), root
    positions (..., T, 3), global positions (..., T, J, 3))``: :func:`jaxcontact.representation.reconstruct.decode`
    by ``rules`` (an :class:`~jaxcontact.InferenceRules`: its mode, rotation, position or velocity, and its drift
    gain k, the velocity mode's pull towards the predicted positions, 0 the paper's prefix sum). ``offsets (J,
    3)`` in cm; ``main_child`` as :func:`jaxcontact.core.bodyparts.main_children` gives it."""
    _check_rules(rules)
    mode, k = rules.mode, rules.drift_gain
    J = len(parents)
    if features.shape[-2:] != (J, 12) or tuple(hip.shape) != tuple(features.shape[:-2]) + (3,):
        raise ValueError(f"features must be (..., T, {J}, 12) and hip (..., T, 3) with the same leading axes, got "
                         f"{tuple(features.shape)} and {tuple(hip.shape)}")
    f = features
    offsets = torch.as_tensor(offsets, dtype=f.dtype, device=f.device)
    root_pos, yaw = integrate_hip(hip, start_pos, start_yaw)
    ry = _from_yaw(yaw)[..., None, :]
    gq = quat_mul(ry, quat_from_2axis(f[..., 6:12]))
    world = root_pos[..., None, :] + quat_rotate(ry, f[..., 0:3])
    if mode == "rotation":
        lq, _ = global_to_local(parents, gq, world)
    else:
        if mode == "velocity":
            steps = quat_rotate(ry, f[..., 3:6])
            if k == 0.0:  # the paper's rule: a prefix sum
                world = world[..., :1, :, :] + torch.cat(
                    [torch.zeros_like(steps[..., :1, :, :]), torch.cumsum(steps[..., :-1, :, :], dim=-3)], dim=-3)
            else:  # each integrated step pulled towards the predicted position
                world = _pulled_path(world, steps, k)
        world = correct_bone_lengths(world, parents, torch.linalg.norm(offsets, dim=-1))
        mc = np.asarray(main_child)
        has = torch.as_tensor(mc >= 0, device=f.device)[:, None]
        child = np.where(mc >= 0, mc, 0).tolist()
        swing = quat_between(quat_rotate(gq, offsets[child]), world[..., child, :] - world)
        gq = torch.where(has, quat_mul(swing, gq), gq)
        lq, _ = global_to_local(parents, gq, world)
    root = world[..., 0, :]
    lq = unroll(lq, dim=-3)
    t = offsets.expand(lq.shape[:-1] + (3,)).clone()
    t[..., 0, :] = root
    _, gp = forward_kinematics(parents, lq, t)
    return lq, root, gp


class Animation(nn.Module):
    """:func:`decode` on one skeleton by one :class:`~jaxcontact.InferenceRules` (its reconstruction):
    ``forward(features, hip, start_pos=None, start_yaw=None)`` → ``(local rotations, root positions, global
    positions)``, physical features and hip."""

    def __init__(self, offsets, parents, main_child, rules: InferenceRules = InferenceRules()):
        super().__init__()
        _check_rules(rules)
        self.register_buffer("offsets", torch.as_tensor(np.asarray(offsets, np.float64)))  # cast to the inputs' dtype
        self.parents, self.main_child = tuple(int(p) for p in parents), tuple(int(c) for c in main_child)
        self.rules = InferenceRules(**rules.reconstruction())

    def forward(self, features, hip, start_pos=None, start_yaw=None):
        return decode(features, hip, self.offsets, start_pos, start_yaw, parents=self.parents,
                      main_child=self.main_child, rules=self.rules)


def animation_module(manifold, rules: InferenceRules | None = None, dtype=torch.float32) -> Animation:
    """:class:`Animation` on a :class:`~jaxcontact.manifold.ManifoldModel`'s skeleton, by its own rules unless
    ``rules`` are given (what :func:`jaxcontact.manifold.animate` computes)."""
    return Animation(np.asarray(manifold.skeleton.offsets), manifold.skeleton.parents, manifold.main_children(),
                     manifold.rules if rules is None else rules).to(dtype)

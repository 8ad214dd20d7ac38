"""The paper's motion representation (Holden et al. 2016 style), in ``jax.numpy``.

Per frame t the character's *root frame* is the hip projected to the floor, yawed so that the smoothed
facing direction maps to +Z. Every joint j gets 12 numbers in that frame:

* ``[0:3]``  position p,
* ``[3:6]``  velocity v: the world displacement t → t+1 rotated into the root frame of t
  (the last frame repeats the previous one),
* ``[6:9]``  forward axis (z column of the joint's global rotation, in the root frame),
* ``[9:12]`` up axis (y column).

The hip signal is ``h_t = (v_x, v_z, ω_y)``: the root's ground displacement t → t+1 in the root frame of
t, and its yaw change in radians per frame. ``integrate_hip`` is its inverse (the paper's ``proj``).
Lengths are centimetres and time is 30 fps once a motion went through :func:`prepare`.
All functions are pure, jit-able, differentiable and batched over leading (clip) axes.
"""

from __future__ import annotations

import math
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..core import rotations as rot
from ..core.profiles import SkeletonProfile
from ..core.skeleton import Skeleton
from ..core.xp import asarray as _asarray
from ..core.xp import namespace

__all__ = [
    "foot_slide",
    "Encoded",
    "JointIndex",
    "joint_index",
    "encode",
    "joint_velocities",
    "next_diff",
    "floor_height",
    "gaussian_smooth",
    "facing_yaw",
    "hip_signal",
    "integrate_hip",
    "wrap_angle",
    "soft_min",
]

SMOOTH_SIGMA = 10.0  # frames at 30 fps, for the facing direction
FLOOR_SOFTNESS = 0.5  # cm, soft minimum of the foot heights


class JointIndex(NamedTuple):
    """Static joint indices a representation needs (hashable, so usable as a static argument)."""

    feet: tuple[int, int, int, int]  # left ankle, left toe, right ankle, right toe
    hips: tuple[int, int]
    shoulders: tuple[int, int]


def joint_index(skeleton: Skeleton, profile: SkeletonProfile) -> JointIndex:
    """The static joint indices (feet, hips, shoulders) of ``skeleton`` under ``profile``; a ``ValueError`` names missing joints."""
    missing = profile.missing(skeleton)
    if missing:
        raise ValueError(f"skeleton lacks the {profile.name} joints {missing}")
    ix = skeleton.index
    return JointIndex(
        feet=profile.foot_indices(skeleton),
        hips=tuple(ix(n) for n in profile.hips),
        shoulders=tuple(ix(n) for n in profile.shoulders),
    )


class Encoded(NamedTuple):
    """A motion in the representation.

    Attributes:
        features: ``(..., F, J, 12)``.
        hip: ``(..., F, 3)`` the hip signal (v_x, v_z, ω_y).
        root_pos: ``(..., F, 3)`` the root frame's origin in the (floor-shifted) world, y = 0.
        root_yaw: ``(..., F)`` the root frame's heading (radians, about +Y, 0 = facing +Z).
        floor: ``(...)`` the floor height that was subtracted (cm).
    """

    features: jax.Array
    hip: jax.Array
    root_pos: jax.Array
    root_yaw: jax.Array
    floor: jax.Array


# ------------------------------------------------------------------------------ building blocks


def wrap_angle(x):
    """Wrap angles to (-π, π]."""
    return jnp.arctan2(jnp.sin(x), jnp.cos(x))


def gaussian_smooth(x, sigma: float, axis: int = -2):
    """Gaussian filter along ``axis`` (edge-replicated borders), as a sum of shifted copies."""
    x = jnp.moveaxis(jnp.asarray(x), axis, 0)
    radius = int(math.ceil(3 * sigma))
    w = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    w = w / w.sum()
    F = x.shape[0]
    idx = np.clip(np.arange(F)[:, None] + np.arange(-radius, radius + 1)[None, :], 0, F - 1)  # (F, K)
    out = jnp.tensordot(x[idx], jnp.asarray(w, x.dtype), axes=[[1], [0]]) if F > 0 else x
    # x[idx]: (F, K, ...) → contract K
    return jnp.moveaxis(out, 0, axis)


def foot_slide(positions, reference_heights, height_limit: float = 2.5):
    """L_foot: ``positions (..., T, K, 3)`` of foot joints in cm (floor at y = 0) and the heights
    ``(..., T, K)`` in cm of the same joints in the motion whose contacts they should keep → the mean over
    frames and joints of w · ‖Δp_xz‖ (cm per frame), w = clamp(2 − 2^(h̄/H), 0, 1) from the reference heights
    (no gradient flows into them). The norm is √(‖Δ‖² + 10⁻⁸) so that its gradient is finite at rest."""
    h = jax.lax.stop_gradient(reference_heights)
    d = positions[..., 1:, :, :] - positions[..., :-1, :, :]
    v = jnp.sqrt(d[..., 0] ** 2 + d[..., 2] ** 2 + 1e-8)
    w = jnp.clip(2.0 - 2.0 ** (0.5 * (h[..., 1:, :] + h[..., :-1, :]) / height_limit), 0.0, 1.0)
    return jnp.mean(w * v)


def soft_min(x, softness: float, axis=-1, length=None):
    """``-s·log(mean(exp(-x/s)))``: between the minimum and the mean, smooth in x. With ``length``,
    only the first ``length`` entries along ``axis`` count."""
    x = jnp.moveaxis(x, axis, -1)
    if length is None:
        n = x.shape[-1]
        return -softness * (jax.nn.logsumexp(-x / softness, axis=-1) - math.log(n))
    length = jnp.asarray(length)
    valid = jnp.arange(x.shape[-1]) < length[..., None] if length.ndim else jnp.arange(x.shape[-1]) < length
    valid = jnp.broadcast_to(valid, x.shape)
    z = jnp.where(valid, -x / softness, -jnp.inf)
    return -softness * (jax.nn.logsumexp(z, axis=-1) - jnp.log(jnp.maximum(length, 1).astype(x.dtype)))


def floor_height(positions, feet, softness: float = FLOOR_SOFTNESS, length=None):
    """Soft minimum over time of the lowest foot joint: ``positions (..., F, J, 3)`` → ``(...)``."""
    h = jnp.min(positions[..., jnp.asarray(feet), 1], axis=-1)
    return soft_min(h, softness, axis=-1, length=length)


def facing_yaw(positions, idx: JointIndex, sigma: float = SMOOTH_SIGMA):
    """Heading per frame from the shoulders and hips, Gaussian-smoothed: ``(..., F, J, 3)`` → ``(..., F)``."""
    p = positions
    across = (p[..., idx.shoulders[0], :] - p[..., idx.shoulders[1], :]) + (
        p[..., idx.hips[0], :] - p[..., idx.hips[1], :]
    )
    fwd = jnp.stack([-across[..., 2], jnp.zeros_like(across[..., 0]), across[..., 0]], axis=-1)  # across × up
    fwd = gaussian_smooth(fwd, sigma, axis=-2)
    fwd = rot.normalize(fwd)
    return jnp.arctan2(fwd[..., 0], fwd[..., 2])


def next_diff(x, axis: int, length=None):
    """x[t+1] - x[t] along the (negative) ``axis``; the last valid entry (``length - 1``, default the
    last) repeats the one before it (zeros for a single frame). ``length`` has the leading shape."""
    assert axis < 0
    F = x.shape[axis]
    if F < 2:
        return jnp.zeros_like(x)
    d = jnp.diff(x, axis=axis)
    d = jnp.concatenate([d, jax.lax.slice_in_dim(d, F - 2, F - 1, axis=d.ndim + axis)], axis=axis)
    if length is not None:
        after = -axis - 1
        L = jnp.asarray(length).reshape(jnp.shape(length) + (1,) * (after + 1))
        t = jnp.arange(F).reshape((F,) + (1,) * after)
        pos = d.ndim + axis
        idx = jnp.broadcast_to(jnp.clip(L - 2, 0, F - 1), d.shape[:pos] + (1,) + d.shape[pos + 1 :])
        prev = jnp.take_along_axis(d, idx, axis=pos)
        d = jnp.where(t >= L - 1, jnp.where(L >= 2, prev, 0), d)
    return d


def joint_velocities(positions, yaw, length=None):
    """The velocity feature: each joint's world displacement t → t+1 rotated into the root frame of t.

    ``positions (..., F, J, 3)`` and headings ``yaw (..., F)`` → ``(..., F, J, 3)`` (the last valid frame
    repeats the one before it; ``length`` as in :func:`next_diff`)."""
    return rot.inv_rotate(rot.from_yaw(yaw)[..., None, :], next_diff(positions, axis=-3, length=length))


def hip_signal(root_pos, root_yaw, length=None):
    """``(..., F, 3)`` root positions (y ignored) and ``(..., F)`` headings → ``h (..., F, 3)``."""
    d = next_diff(root_pos, axis=-2, length=length)
    d_local = rot.inv_rotate(rot.from_yaw(root_yaw), d)
    w = wrap_angle(next_diff(root_yaw, axis=-1, length=length))
    return jnp.stack([d_local[..., 0], d_local[..., 2], w], axis=-1)


def integrate_hip(hip, start_pos=None, start_yaw=None):
    """The paper's ``proj``: the hip signal ``(..., F, 3)`` and a start root position ``(..., 3)`` and
    heading ``(...)`` → root positions ``(..., F, 3)`` (y = 0) and headings ``(..., F)``.
    θ_{t+1} = θ_t + ω_t;  x_{t+1} = x_t + R_y(θ_t)·(v_x, 0, v_z). Defaults start at the origin facing +Z."""
    xp = namespace(hip)  # jax.numpy, or torch's for the torch twin (jaxcontact.core.xp)
    hip = _asarray(xp, hip)
    lead = tuple(hip.shape[:-2])
    start_pos = xp.zeros(lead + (3,), dtype=hip.dtype) if start_pos is None else _asarray(xp, start_pos, dtype=hip.dtype)
    start_yaw = xp.zeros(lead, dtype=hip.dtype) if start_yaw is None else _asarray(xp, start_yaw, dtype=hip.dtype)
    w = hip[..., 2]
    yaw = start_yaw[..., None] + xp.concat([xp.zeros_like(w[..., :1]), xp.cumulative_sum(w[..., :-1], axis=-1)], axis=-1)
    step = xp.stack([hip[..., 0], xp.zeros_like(w), hip[..., 1]], axis=-1)
    step = rot.rotate(rot.from_yaw(yaw), step)
    pos = xp.concat([xp.zeros_like(step[..., :1, :]), xp.cumulative_sum(step[..., :-1, :], axis=-2)], axis=-2)
    pos = pos + (start_pos * _asarray(xp, [1.0, 0.0, 1.0], dtype=hip.dtype))[..., None, :]
    return pos, yaw


# ------------------------------------------------------------------------------ the representation


@partial(jax.jit, static_argnames=("idx",))
def encode(global_rotations, global_positions, idx: JointIndex, length=None) -> Encoded:
    """Global joint rotations ``(..., F, J, 4)`` and positions ``(..., F, J, 3)`` (cm, 30 fps) →
    :class:`Encoded`.

    ``length`` (``(...)`` ints, optional) marks clips padded at the end by repeating their last frame
    (see :func:`pad_frames`): the frames from ``length`` on do not affect the valid ones, so clips of
    many lengths share one compiled function."""
    gq = jnp.asarray(global_rotations)
    gp = jnp.asarray(global_positions)
    floor = floor_height(gp, idx.feet, length=length)
    gp = gp - jnp.stack([jnp.zeros_like(floor), floor, jnp.zeros_like(floor)], -1)[..., None, None, :]
    yaw = facing_yaw(gp, idx)
    root_pos = gp[..., 0, :] * jnp.array([1.0, 0.0, 1.0], gp.dtype)
    ry = rot.from_yaw(yaw)[..., None, :]  # (..., F, 1, 4)
    pos = rot.inv_rotate(ry, gp - root_pos[..., None, :])
    vel = joint_velocities(gp, yaw, length=length)
    axes = rot.to_2axis(rot.inv_mul(ry, gq))
    feats = jnp.concatenate([pos, vel, axes], axis=-1)
    return Encoded(feats, hip_signal(root_pos, yaw, length=length), root_pos, yaw, floor)

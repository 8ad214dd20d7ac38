"""From the representation back to animation: the paper's three reconstruction modes.

* ``rotation``: the 2-axis rotations only. Root-frame rotations become global ones with the heading
  integrated from the hip signal, then parent-local; FK with the skeleton's bone offsets; the root
  position is the integrated ground path plus the root joint's own (root-frame) position.
* ``position``: joint positions with the bone lengths restored from the root outwards (supplement
  Eq. 1), then each joint's rotation is the predicted one with the minimal swing that aims its bone
  at the corrected position of its main child (keeping the predicted twist); FK as above.
* ``velocity``: positions by integrating the joint velocities from the first frame,
  ``p_{t+1} = p_t + R_root(t)·v_t`` (the paper's rule), then as ``position``; the integration is
  :meth:`jaxcontact.InferenceRules.integrate_steps`, which may pull each step towards the predicted
  position (a departure the rules name).

The mode and the integration are an :class:`~jaxcontact.InferenceRules`, the one home of both.

``decode`` is pure, jit-able and differentiable; ``reconstruct`` returns a :class:`~jaxcontact.Motion`
in the input's world frame and file units.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ..core import rotations as rot
from ..core.batching import bucket_size, pad_frames
from ..core.motion import Motion
from ..core.rules import RECONSTRUCTION_MODES as MODES
from ..core.rules import InferenceRules
from ..core.skeleton import Skeleton, forward_kinematics_arrays, global_to_local_arrays, tree_levels
from ..core.xp import asarray as _asarray
from ..core.xp import namespace, set_rows
from .features import Encoded, integrate_hip

__all__ = ["MODES", "decode", "decode_arrays", "reconstruct", "correct_bone_lengths"]

def correct_bone_lengths(positions, parents: tuple[int, ...], lengths):
    """Supplement Eq. 1, root outwards: p_i ← p'_parent + b_i · normalise(p_i − p'_parent)."""
    xp = namespace(positions)
    p = _asarray(xp, positions)
    lengths = _asarray(xp, lengths, dtype=p.dtype)
    for level in tree_levels(parents):
        js, ps = list(level.joints), list(level.parents)
        d = rot.normalize(p[..., js, :] - p[..., ps, :])
        p = set_rows(p, js, p[..., ps, :] + lengths[np.asarray(js)][:, None] * d, xp)
    return p


def decode_arrays(features, hip, offsets, start_pos=None, start_yaw=None, *, parents, main_child,
                  rules: InferenceRules = InferenceRules()):
    """:func:`decode` in the namespace of its arrays (``jax.numpy``, or torch's for the torch twin:
    :mod:`jaxcontact.core.xp`), not compiled: the one implementation both call."""
    if not isinstance(rules, InferenceRules):
        raise TypeError(f"rules must be an InferenceRules, got {type(rules).__name__}")
    mode = rules.mode
    xp = namespace(features, hip)
    f = _asarray(xp, features)
    J = len(parents)
    if f.ndim < 3 or tuple(f.shape[-2:]) != (J, 12) or tuple(hip.shape[-2:]) != (f.shape[-3], 3):
        raise ValueError(f"features must be (..., T, {J}, 12) and hip (..., T, 3), got {tuple(f.shape)} and "
                         f"{tuple(hip.shape)}")
    offsets = _asarray(xp, offsets, dtype=f.dtype)
    root_pos, yaw = integrate_hip(hip, start_pos, start_yaw)
    ry = rot.from_yaw(yaw)[..., None, :]
    gq = rot.mul(ry, rot.from_2axis(f[..., 6:12]))
    world = root_pos[..., None, :] + rot.rotate(ry, f[..., 0:3])
    if mode == "rotation":
        lq, _ = global_to_local_arrays(parents, gq, world, xp)
        root = world[..., 0, :]
    else:
        if mode == "velocity":
            world = rules.integrate_steps(world, rot.rotate(ry, f[..., 3:6]), xp)
        lengths = xp.linalg.vector_norm(offsets, axis=-1)
        world = correct_bone_lengths(world, parents, lengths)
        mc = np.asarray(main_child)
        has = _asarray(xp, (mc >= 0)[:, None])
        child = np.where(mc >= 0, mc, 0)
        u = rot.rotate(gq, offsets[child])  # where the predicted rotation points the bone
        d = world[..., child, :] - world
        swing = rot.between(u, d)
        gq = xp.where(has, rot.mul(swing, gq), gq)
        lq, _ = global_to_local_arrays(parents, gq, world, xp)
        root = world[..., 0, :]
    lq = rot.unroll(lq, axis=-3)  # consecutive frames in one hemisphere
    t = xp.broadcast_to(offsets, tuple(lq.shape[:-1]) + (3,))
    t = set_rows(t, [0], root[..., None, :], xp)
    _, gp = forward_kinematics_arrays(parents, lq, t, xp)
    return lq, root, gp


@partial(jax.jit, static_argnames=("parents", "main_child", "rules"))
def decode(features, hip, offsets, start_pos, start_yaw, *, parents, main_child, rules=InferenceRules()):
    """Representation → local rotations ``(..., F, J, 4)`` and root translations ``(..., F, 3)``
    (centimetres, floor at y = 0), plus global positions ``(..., F, J, 3)`` after FK.

    Args:
        features: ``(..., F, J, 12)``; hip: ``(..., F, 3)``.
        offsets: ``(J, 3)`` bone offsets in cm (the root's is ignored).
        start_pos, start_yaw: the first frame's root position ``(..., 3)`` and heading ``(...)``.
        parents, main_child: static skeleton tuples (see :func:`jaxcontact.core.bodyparts.main_children`).
        rules: :class:`~jaxcontact.InferenceRules` (static: each compiles once): its ``mode`` (``rotation``,
            ``position`` or ``velocity``) and, for ``velocity``, how the velocities are integrated
            (:meth:`~jaxcontact.InferenceRules.integrate_steps`).
    """
    return decode_arrays(jnp.asarray(features), jnp.asarray(hip), offsets, start_pos, start_yaw, parents=parents,
                         main_child=main_child, rules=rules)


def reconstruct(enc: Encoded, prepared: Motion, scale: float, main_child, rules: InferenceRules = InferenceRules()) -> Motion:
    """Decode an encoded clip into a :class:`Motion` on the prepared skeleton, back in the input's
    world frame (floor restored) and file units (``scale`` cm per unit), at 30 fps, by ``rules`` (see
    :func:`decode`)."""
    skel = prepared.skeleton
    F = np.shape(enc.features)[0]
    size = bucket_size(F)  # frames are padded so clips of many lengths share one compiled decode
    lq, root, _ = decode(
        pad_frames(enc.features, size), pad_frames(enc.hip, size), skel.offsets,
        np.asarray(enc.root_pos)[0], np.asarray(enc.root_yaw)[0],
        parents=skel.parents, main_child=tuple(main_child), rules=rules,
    )
    lq = np.asarray(lq, dtype=np.float64)[:F]  # cut in numpy: no slicing program per clip length
    root = np.asarray(root, dtype=np.float64)[:F]
    root[:, 1] += float(enc.floor)
    offsets = np.asarray(skel.offsets, dtype=np.float64) / scale
    trans = np.broadcast_to(offsets, lq.shape[:-1] + (3,)).copy()
    trans[:, 0] = root / scale
    ends = tuple((j, tuple(v / scale for v in off)) for j, off in skel.end_sites)
    return Motion(Skeleton(skel.names, skel.parents, offsets, ends), lq, trans, prepared.frame_time, prepared.channels)

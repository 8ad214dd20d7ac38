"""Contact-based foot locking: an IK post-process on a reconstructed animation.

This is the post-process the paper compares against (its Table 4, the "IK post-processing" of the
baselines; spec §5.7), not part of its method: the paper argues that locking feet by IK can undermine the
style, and that its manifold should make it unnecessary. It is here so that the comparison can be run,
and as a tool for an animator who wants planted feet whatever the model gives.

For each leg, a contact signal (one per frame: the frames on which that leg's foot should stay put) fixes
the ground position (x, z) of its toe at the frame the contact starts and holds it until the contact ends;
the ankle goes where the animated foot puts it from the held toe, so the foot keeps its animated
orientation and every height stays the animation's (a heel may lift and the foot roll about its toe; no
foot is lifted to reach a hold, which would lower Fv by raising the feet rather than by planting them).
When a contact ends the held position is released smoothly: its offset from the animation halves every
``half_life`` frames. A hold the leg could reach only by straightening the knee past the animation's own
extension and past :data:`STRAIGHTEST` of its length slides towards the animation just enough
(:func:`within_reach`). The leg is posed to reach the ankle's target with an analytic two-bone IK (upper
and lower leg, bone lengths kept, the knee bending in the plane the animation's knee gives). Every other
joint's local rotation, and the root's path, are left as they are.

:func:`lock_feet` is pure, jit-able, works over any leading batch axes and is differentiable (it is a
composition of smooth functions away from a fully stretched leg, and of ``where`` selects).
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ..core import rotations as rot
from ..core.motion import Motion
from ..core.skeleton import Skeleton, forward_kinematics

__all__ = ["HALF_LIFE", "RADIUS_CM", "STRAIGHTEST", "held_targets", "leg_chains", "lock_feet", "lock_motion",
           "lock_profile_motion", "two_bone_ik", "within_reach"]

HALF_LIFE = 4.0  # frames (at 30 fps) over which a released foot's offset halves, by default
RADIUS_CM = 5.0  # the leash of a held foot, by default: no pose is pulled further than this
STRAIGHTEST = 0.998  # a hold never asks the hip-to-ankle distance for more of the leg's length (knee ≈ 7°)


def leg_chains(skeleton: Skeleton, feet) -> tuple[tuple[int, int, int, int], ...]:
    """``(upper leg, lower leg, ankle, toe)`` joint indices of each leg, from ``feet`` = (left ankle, left
    toe, right ankle, right toe) (a profile's :meth:`foot_indices`) and the skeleton's parents: the toe must
    be the ankle's child, and the ankle must have a parent and grandparent below the root."""
    feet = tuple(int(j) for j in feet)
    if len(feet) % 2:
        raise ValueError(f"feet must be (ankle, toe) pairs, got {feet}")
    par = skeleton.parents
    names = skeleton.names
    out = []
    for ankle, toe in zip(feet[0::2], feet[1::2]):
        if par[toe] != ankle:
            raise ValueError(f"foot locking needs the toe to be the ankle's child: the toe {names[toe]!r} has the parent "
                             f"{names[par[toe]] if par[toe] >= 0 else None!r}, not the ankle {names[ankle]!r}")
        knee = par[ankle]
        upper = par[knee] if knee >= 0 else -1
        if knee < 0 or upper < 0 or par[upper] < 0:
            raise ValueError(f"foot locking needs two leg bones above {names[ankle]!r} below the root")
        out.append((upper, knee, ankle, toe))
    return tuple(out)


def held_targets(xz, contact, half_life: float = HALF_LIFE, radius: float | None = None):
    """Held ground positions: ``xz (..., F, K, 2)`` (K joints of one leg), ``contact (..., F)`` booleans →
    ``(..., F, K, 2)``. On a contact the position of its first frame is held; after it, the offset from the
    animation decays by half every ``half_life`` frames (the release frame, the first without contact, still
    holds; with 0 the frame after it is the animation's); elsewhere the animation's.
    ``radius`` (same units): a held position the animation has moved further from than this is dragged
    along, on a leash of that length, so that no pose is pulled further than ``radius`` (None: no limit)."""
    xz = jnp.asarray(xz)
    c = jnp.asarray(contact, bool)
    decay = 0.0 if half_life <= 0 else 0.5 ** (1.0 / float(half_life))
    p_f = jnp.moveaxis(xz, -3, 0)
    c_f = jnp.moveaxis(c, -1, 0)

    def step(carry, xs):
        held, off, prev = carry
        p, ct = xs
        held = jnp.where((ct & ~prev)[..., None, None], p, held)
        if radius is not None:
            gap = rot.safe_norm(held - p, keepdims=True)
            held = p + (held - p) * jnp.minimum(1.0, float(radius) / jnp.maximum(gap, 1e-9))
        off = jnp.where((~ct & prev)[..., None, None], held - p, off * decay)
        target = jnp.where(ct[..., None, None], held, p + off)
        # the release frame keeps the held position (off = held − p); afterwards the offset decays
        return (held, off, ct), target

    init = (p_f[0], jnp.zeros_like(p_f[0]), jnp.zeros_like(c_f[0]))
    _, out = jax.lax.scan(step, init, (p_f, c_f))
    return jnp.moveaxis(out, 0, -3)


def within_reach(a, held, anim, reach):
    """A held point slid towards the animation's just enough to lie within ``reach`` of the hip joint ``a``:
    ``held + s · (anim − held)`` with the smallest s in [0, 1] that gives a distance of at most ``reach``
    (1 when even the animation's point is further). Points ``(..., 3)``, ``reach (..., 1)``; returns the
    point and s ``(..., 1)``."""
    w, v = held - a, anim - held
    vv = jnp.sum(v * v, -1, keepdims=True)
    wv = jnp.sum(w * v, -1, keepdims=True)
    c = jnp.sum(w * w, -1, keepdims=True) - reach * reach
    slide = (c > 0) & (vv > 1e-12)
    disc = jnp.where(slide, jnp.maximum(wv * wv - vv * c, 1e-12), 1.0)  # safe values where unused (finite grads)
    s = (-wv - jnp.sqrt(disc)) / jnp.where(slide, vv, 1.0)
    s = jnp.where(c <= 0, 0.0, jnp.where(slide, jnp.clip(s, 0.0, 1.0), 1.0))
    return held + s * v, s


def two_bone_ik(a, b, target, l1, l2, pole_hint):
    """Knee and ankle positions reaching ``target`` from the hip joint ``a`` with bone lengths ``l1``, ``l2``,
    the knee in the plane of ``a``, ``target`` and the animation's knee ``b`` (``pole_hint`` breaks the tie
    of a straight leg). A target out of reach (or too near) gives the ankle on the line to it at the
    nearest distance the leg reaches. Points ``(..., 3)``, lengths scalars or ``(..., 1)``."""
    to = target - a
    dist = rot.safe_norm(to, keepdims=True)
    u = to / jnp.maximum(dist, 1e-6)
    lo, hi = jnp.abs(l1 - l2) + 1e-4, l1 + l2 - 1e-4
    d = jnp.clip(dist, lo, hi)
    perp = lambda v: v - jnp.sum(v * u, -1, keepdims=True) * u  # noqa: E731
    v = perp(b - a) + 1e-3 * perp(pole_hint)
    v = v / jnp.maximum(rot.safe_norm(v, keepdims=True), 1e-9)
    cos_a = jnp.clip((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d), -1.0, 1.0)
    sin_a = jnp.sqrt(jnp.maximum(1.0 - cos_a * cos_a, 0.0))
    knee = a + l1 * (cos_a * u + sin_a * v)
    return knee, a + d * u


@partial(jax.jit, static_argnames=("parents", "legs", "half_life", "radius"))
def lock_feet(local_rotations, local_translations, contacts, *, parents, legs, half_life: float = HALF_LIFE,
              radius: float | None = None):
    """Lock the feet of an animation on its contacts (module docstring).

    Args:
        local_rotations: ``(..., F, J, 4)``; local_translations: ``(..., F, J, 3)``, as
            :func:`jaxcontact.forward_kinematics` takes them (the root's is its position; y is up).
        contacts: ``(..., F, L)`` booleans (or values > 0.5), one column per leg of ``legs``.
        parents: the skeleton's parents; legs: :func:`leg_chains` (static).
        half_life: frames over which a released foot's offset halves (static).
        radius: the leash of a held position, in the translations' units (static; :func:`held_targets`;
            None: no leash; :data:`RADIUS_CM` is the commands' and :func:`jaxcontact.manifold.model.lock`'s).

    Returns:
        ``(local rotations, global positions (..., F, J, 3))`` of the locked animation; the translations
        are unchanged.
    """
    lq = jnp.asarray(local_rotations)
    t = jnp.asarray(local_translations, lq.dtype)
    c = jnp.asarray(contacts)
    c = c if c.dtype == bool else c > 0.5
    if c.shape[-1] != len(legs) or c.shape[:-1] != lq.shape[:-2]:
        raise ValueError(f"contacts must be (..., frames, {len(legs)}) matching rotations {lq.shape}, got {c.shape}")
    gq, gp = forward_kinematics(parents, lq, t)
    forward = rot.rotate(gq[..., 0, :], jnp.array([0.0, 0.0, 1.0], lq.dtype))
    for i, (up, kn, an, toe) in enumerate(legs):
        # the toe's ground position held; the ankle where the animated foot puts it from there
        held = held_targets(gp[..., [toe], :][..., [0, 2]], c[..., i], half_life, radius)[..., 0, :]
        a, b, cc = gp[..., up, :], gp[..., kn, :], gp[..., an, :]
        foot = gp[..., toe, :] - cc
        ankle_t = gp[..., toe, :].at[..., [0, 2]].set(held) - foot
        l1 = rot.safe_norm(t[..., kn, :], keepdims=True)
        l2 = rot.safe_norm(t[..., an, :], keepdims=True)
        # no hold the leg cannot reach, and none that straightens the knee past the animation's own or past
        # STRAIGHTEST of its reach: the hold slides towards the animation instead, so heights stay exact
        full = l1 + l2
        reach = jnp.minimum(full - 2e-4, jnp.maximum(rot.safe_norm(cc - a, keepdims=True), STRAIGHTEST * full))
        ankle_t, _ = within_reach(a, ankle_t, cc, reach)
        knee, ankle = two_bone_ik(a, b, ankle_t, l1, l2, forward)
        s1 = rot.between(b - a, knee - a)
        g_up = rot.mul(s1, gq[..., up, :])
        s2 = rot.between(rot.rotate(s1, cc - b), ankle - knee)
        g_kn = rot.mul(s2, rot.mul(s1, gq[..., kn, :]))
        g_an = gq[..., an, :]  # the foot keeps its animated orientation, so the toe lands on its hold
        # frames whose targets are the animation's own keep their rotations bit for bit
        moved = jnp.any(jnp.abs(ankle_t - cc) > 1e-6, axis=-1, keepdims=True)
        for j, q in ((up, rot.inv_mul(gq[..., parents[up], :], g_up)), (kn, rot.inv_mul(g_up, g_kn)),
                     (an, rot.inv_mul(g_kn, g_an))):
            old = lq[..., j, :]
            q = jnp.where(jnp.sum(q * old, -1, keepdims=True) < 0, -q, q)  # the input's hemisphere
            lq = lq.at[..., j, :].set(jnp.where(moved, q, old))
    _, gp = forward_kinematics(parents, lq, t)
    return lq, gp


def lock_motion(motion: Motion, feet, contacts, half_life: float = HALF_LIFE, radius: float | None = None) -> Motion:
    """:func:`lock_feet` on a :class:`~jaxcontact.Motion` (y up; ``radius`` in its units, e.g. ``RADIUS_CM /
    profile.scale``): ``feet`` (left ankle, left toe, right ankle, right toe) indices, ``contacts (F, 2)`` →
    the same motion with its legs' rotations locked (computed in float32; every rotation the lock leaves
    alone keeps the input's own values)."""
    legs = leg_chains(motion.skeleton, feet)
    c = np.asarray(contacts)
    if c.shape != (motion.num_frames, len(legs)):
        raise ValueError(f"contacts must be ({motion.num_frames}, {len(legs)}) for a {motion.num_frames}-frame motion, "
                         f"got {c.shape}")
    q32 = np.asarray(motion.rotations, np.float32)
    lq, _ = lock_feet(jnp.asarray(q32), jnp.asarray(motion.translations, jnp.float32), jnp.asarray(c > 0.5),
                      parents=tuple(motion.skeleton.parents), legs=legs, half_life=float(half_life),
                      radius=None if radius is None else float(radius))
    lq = np.asarray(lq)
    out = np.array(motion.rotations, copy=True)
    changed = np.any(lq != q32, axis=-1)
    out[changed] = lq[changed]
    return dataclasses.replace(motion, rotations=out)


def lock_profile_motion(motion: Motion, profile, contacts, half_life: float = HALF_LIFE,
                        radius_cm: float | None = RADIUS_CM) -> Motion:
    """:func:`lock_motion` of a motion on a skeleton ``profile`` reads (a
    :class:`~jaxcontact.core.profiles.SkeletonProfile`): its feet, and ``radius_cm`` in the motion's own units."""
    return lock_motion(motion, profile.foot_indices(motion.skeleton), contacts, half_life=half_life,
                       radius=None if radius_cm is None else radius_cm / profile.scale)

"""The hip dials' array maths, written once over the array API standard: the slow and fast parts of a hip
signal, its gait phase and re-timing, the encoder's hidden root, and how the departures' dials change the
generator's hip. :mod:`jaxcontact.transfer.api` calls these with ``jax.numpy`` arrays (inside ``jit``,
``vmap`` and ``grad``) and :mod:`jaxcontact.torch` with torch tensors (through ``array_api_compat``), so a
change to a dial is made here, once, for both.

Every function takes arrays of one namespace and returns arrays of it; leading axes are batch axes. Numbers
that are not arrays (frame counts, the gait fits) are numpy. The dials' weights are scalars or one per
window ``(B,)``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from array_api_compat import array_namespace

from ..representation.prepare import FPS

__all__ = ["slow_part", "hide_root", "sinusoid_fits", "gait_phase", "has_gait", "walks", "interp", "retime", "registered_phases",
           "in_step", "style_gait", "dialled_hip", "GAIT_PERIODS", "TIMING_MIN_AMPLITUDE",
           "STYLE_GAIT_MAX_CADENCE_RATIO", "WALK_MIN_SPEED"]

GAIT_PERIODS = (12.0, 128.0)  # the gait cycles gait_phase looks for, in frames (0.4 to 4.3 s at 30 fps)
TIMING_MIN_AMPLITUDE = 0.3  # gait_phase's amplitude below which a window has no gait to re-time
STYLE_GAIT_MAX_CADENCE_RATIO = 1.25  # the "gait" style dial re-times only gaits within this ratio of strides a window
# a window whose root travels slower than this (cm/s, its mean ground velocity) does not walk: on the Bandai-Namco
# training takes the slowest walking window goes 37.8 cm/s and no dataset-1 action's median window 15 cm/s
WALK_MIN_SPEED = 25.0


def slow_part(hip, frames: int):
    """The centred moving average of ``hip (..., T, C)`` over ``frames`` (odd) frames along T, the ends
    mirrored (frame −k is frame k, frame T−1+k is frame T−1−k); T must exceed ``frames // 2``."""
    xp = array_namespace(hip)
    p = frames // 2
    T = hip.shape[-2]
    if T <= p:
        raise ValueError(f"a {frames}-frame moving average needs more than {p} frames, got {T}")
    padded = xp.concat([xp.flip(hip[..., 1 : p + 1, :], axis=-2), hip, xp.flip(hip[..., T - 1 - p : T - 1, :], axis=-2)],
                       axis=-2)
    c = xp.cumulative_sum(padded, axis=-2, include_initial=True)
    return (c[..., frames:, :] - c[..., :-frames, :]) / frames


def hide_root(features):
    """Physical features ``(..., T, J, 12)`` → the same with the hip hidden: positions relative to the hip
    joint, velocities their frame-to-frame change (the last frame repeating the one before; zeros for a single
    frame), orientations kept."""
    xp = array_namespace(features)
    pos = features[..., 0:3] - features[..., 0:1, 0:3]
    if pos.shape[-3] < 2:
        vel = xp.zeros_like(pos)
    else:
        d = pos[..., 1:, :, :] - pos[..., :-1, :, :]
        vel = xp.concat([d, d[..., -1:, :, :]], axis=-3)
    return xp.concat([pos, vel, features[..., 6:12]], axis=-1)


@functools.lru_cache(maxsize=8)
def sinusoid_fits(T: int, n: int = 256):
    """For ``n`` frequencies ω of cycles of :data:`GAIT_PERIODS` frames, the least-squares fit of
    c + a·cos ωτ + b·sin ωτ (τ = t − (T − 1)/2) as a matrix ``(n, 3, T)`` and the basis ``(n, T, 3)``
    (float64 numpy arrays, read-only: computed once per length and shared)."""
    tau = np.arange(T) - (T - 1) / 2
    omega = np.linspace(2 * np.pi / GAIT_PERIODS[1], 2 * np.pi / GAIT_PERIODS[0], n)
    basis = np.stack([np.ones((n, T)), np.cos(omega[:, None] * tau), np.sin(omega[:, None] * tau)], -1)
    out = omega, tau, np.linalg.pinv(basis), basis
    for a in out:
        a.flags.writeable = False
    return out


def _one_hot(xp, index, n: int, dtype):
    """``index (...)`` → ``(..., n)`` of 0 and 1: gathers by a product and a sum, exact and portable."""
    return xp.astype(xp.arange(n) == index[..., None], dtype)


def gait_phase(probability, fits=None):
    """The gait cycle's phase of each frame from contact probabilities ``(..., T, 2)`` (left, right), as a
    steady cycle over the window: s = left − right is a wave of one cycle a stride, fitted by least squares
    with c + A·cos(ω(t − (T − 1)/2) − θ) for 256 frequencies ω of cycles of :data:`GAIT_PERIODS` frames; at
    the best fit (the first where two tie) the phase is ω·(t − (T − 1)/2) − θ: radians, 2π a stride, 0 in
    the middle of the left foot's single support. Also the fitted amplitude A ``(...,)`` (about 1.2 for a
    walk, 0 where neither foot alternates). ``fits``: :func:`sinusoid_fits` of the window's length, as arrays
    of the probabilities' namespace (default: converted here)."""
    xp = array_namespace(probability)
    sig = probability[..., 0] - probability[..., 1]
    T = sig.shape[-1]
    if fits is None:
        fits = tuple(xp.asarray(np.array(a), dtype=sig.dtype) for a in sinusoid_fits(T))  # a writable copy (torch)
    omega, tau, fit, basis = fits
    coef = xp.tensordot(sig, fit, axes=([sig.ndim - 1], [2]))  # (..., n, 3)
    proj = xp.tensordot(sig, basis, axes=([sig.ndim - 1], [1]))  # (..., n, 3)
    explained = xp.sum(coef * proj, axis=-1)  # (..., n)
    pick = _one_hot(xp, xp.argmax(explained, axis=-1), omega.shape[0], sig.dtype)
    c = xp.sum(coef * pick[..., None], axis=-2)  # (..., 3)
    w = xp.sum(omega * pick, axis=-1)
    phase = w[..., None] * tau - xp.atan2(c[..., 2], c[..., 1])[..., None]
    return phase, xp.hypot(c[..., 1], c[..., 2])


def interp(x, xs, fs):
    """``numpy.interp`` row by row, as ``jnp.interp`` computes it (clamped to the ends): ``x (..., N)`` read off
    the non-decreasing ``xs (..., T)`` against ``fs (..., T)`` or ``(..., T, C)``."""
    xp = array_namespace(x, xs, fs)
    T = xs.shape[-1]
    i = xp.sum(xp.astype(xs[..., None, :] <= x[..., :, None], xp.int32), axis=-1)  # searchsorted, side "right"
    i = xp.clip(i, 1, T - 1)
    lo, hi = _one_hot(xp, i - 1, T, xs.dtype), _one_hot(xp, i, T, xs.dtype)  # (..., N, T)
    x0, x1 = xp.sum(lo * xs[..., None, :], axis=-1), xp.sum(hi * xs[..., None, :], axis=-1)
    vector = fs.ndim == xs.ndim + 1
    if vector:
        f0, f1 = lo @ fs, hi @ fs  # (..., N, C): one-hot rows pick frames exactly
        x, x0, x1 = x[..., None], x0[..., None], x1[..., None]
        first, last, below, above = fs[..., :1, :], fs[..., -1:, :], xs[..., :1, None], xs[..., -1:, None]
    else:
        f0, f1 = xp.sum(lo * fs[..., None, :], axis=-1), xp.sum(hi * fs[..., None, :], axis=-1)
        first, last, below, above = fs[..., :1], fs[..., -1:], xs[..., :1], xs[..., -1:]
    dx = x1 - x0
    flat = xp.abs(dx) <= float(np.spacing(np.finfo(np.float64 if xs.dtype == xp.float64 else np.float32).eps))
    f = xp.where(flat, f0, f0 + ((x - x0) / xp.where(flat, xp.ones_like(dx), dx)) * (f1 - f0))
    f = xp.where(x < below, first, f)
    return xp.where(x > above, last, f)


def retime(signal, phase, target):
    """``signal (..., T, C)`` of phase ``phase (..., T)`` (non-decreasing) re-timed so that frame t shows the
    signal where its phase is ``target[..., t]``, each target first moved by whole cycles (2π) into the
    phase's range, then read off by linear interpolation (clamped where the range is under a cycle)."""
    xp = array_namespace(signal, phase, target)
    two_pi = 2 * math.pi
    lo, hi = phase[..., :1], phase[..., -1:]
    q = target + two_pi * xp.ceil(xp.clip(lo - target, min=0.0) / two_pi)
    q = q - two_pi * xp.ceil(xp.clip(q - hi, min=0.0) / two_pi)
    frames = xp.broadcast_to(xp.arange(phase.shape[-1], dtype=phase.dtype), phase.shape)
    t = interp(q, phase, frames)
    return interp(t, frames, signal)


def _weight(xp, w, like):
    """A dial's weight (a number, a scalar array or one per window ``(B,)``) shaped to broadcast against
    ``like (B, ...)``."""
    if not hasattr(w, "shape") or w.ndim == 0:
        return w
    return xp.reshape(w, tuple(w.shape) + (1,) * (like.ndim - w.ndim))


def has_gait(phase, amplitude):
    """Whether a window's gait phase ``(..., T)`` and amplitude ``(...,)`` (:func:`gait_phase`) show a steady gait:
    alternating steps (:data:`TIMING_MIN_AMPLITUDE`) over a cycle or more."""
    return (amplitude > TIMING_MIN_AMPLITUDE) & (phase[..., -1] - phase[..., 0] >= 2 * math.pi)


def walks(probability, hip, fits=None):
    """Whether a window walks ``(...,)``: a steady gait (:func:`has_gait`) in the contact probabilities
    ``(..., T, 2)`` of its raw hip ``(..., T, 3)`` (cm a frame at 30 fps), which travels at least
    :data:`WALK_MIN_SPEED`."""
    xp = array_namespace(probability, hip)
    v = xp.mean(hip[..., 0:2], axis=-2) * FPS
    return has_gait(*gait_phase(probability, fits)) & (xp.linalg.vector_norm(v, axis=-1) >= WALK_MIN_SPEED)


def registered_phases(prob0, probk, fits=None):
    """The gait phases ``(B, T)`` of two hips from their contact probabilities ``(B, T, 2)`` (f_δ's, with no
    gradient through them: the caller's), the second moved by whole cycles to lie within half a cycle of the
    first on average, and whether a window can be re-timed: both show a gait (:data:`TIMING_MIN_AMPLITUDE`)
    spanning a cycle or more. Returns ``(p0, pk, ok, spans)``, ``spans`` each phase's extent ``(2, B)``."""
    xp = array_namespace(prob0, probk)
    (p0, a0), (pk, ak) = gait_phase(prob0, fits), gait_phase(probk, fits)
    two_pi = 2 * math.pi
    pk = pk - two_pi * xp.round(xp.mean(pk - p0, axis=-1, keepdims=True) / two_pi)
    spans = xp.stack([p0[..., -1] - p0[..., 0], pk[..., -1] - pk[..., 0]])
    return p0, pk, has_gait(p0, a0) & has_gait(pk, ak), spans


def in_step(prob0, probk, fast0, fastk, w, gait_change, fits=None, prob_content=None):
    """The ``"timing"`` contact dial's change to H₀: the gaits ``fast0`` of H₀ and ``fastk`` of the contact
    motion ``(B, T, 3)`` (what their moving averages leave) both re-timed to the phase (1 − w)·φ₀ + w·φ_k, the
    contact motion's phase moved by whole cycles to lie within half a cycle of H₀'s on average, and blended
    (1 − w)·H₀'s + w·the contact motion's, minus H₀'s gait: 0 at w = 0, the ``"gait"`` rule's change at
    w = 1. Windows where either has no gait (:data:`TIMING_MIN_AMPLITUDE`) or either phase spans less than a
    cycle keep ``gait_change``, the ``"gait"`` rule's. ``prob0``, ``probk``: the two hips' contact
    probabilities; ``prob_content``: the content's own, whose gait a window needs too when given (a content
    that does not walk has no steps to re-time, whatever steps the generator's hip shows). Returns the change
    and whether each window was re-timed ``(B,)``."""
    xp = array_namespace(fast0, fastk)
    p0, pk, ok, _ = registered_phases(prob0, probk, fits)
    if prob_content is not None:
        ok = ok & has_gait(*gait_phase(prob_content, fits))
    wp = _weight(xp, w, p0)
    target = (1.0 - wp) * p0 + wp * pk
    wf = _weight(xp, w, fast0)
    blend = (1.0 - wf) * retime(fast0, p0, target) + wf * retime(fastk, pk, target)
    return xp.where(ok[..., None, None], blend - fast0, gait_change), ok


def style_gait(prob0, probs, H0, hs, w, frames: int, fits=None):
    """The ``"gait"`` style dial's change to H₀ (normalised hips ``(B, T, 3)``): the style motion's gait
    re-timed into H₀'s steps, towards which H₀'s own moves by ``w``, re-centred (its moving average removed) so
    that it adds no path; 0 where either hip has no gait to re-time or the two cadences differ by more than
    :data:`STYLE_GAIT_MAX_CADENCE_RATIO` (one gait onto another of a different cadence, a walk's onto a run,
    is not a style). ``prob0``, ``probs``: the two hips' contact probabilities. Returns the change and whether
    each window's gait was moved ``(B,)``."""
    xp = array_namespace(H0, hs)
    fast0, fasts = H0 - slow_part(H0, frames), hs - slow_part(hs, frames)
    p0, ps, ok, spans = registered_phases(prob0, probs, fits)
    change = _weight(xp, w, fast0) * (retime(fasts, ps, p0) - fast0)
    change = change - slow_part(change, frames)
    ok = ok & (xp.max(spans, axis=0) <= STYLE_GAIT_MAX_CADENCE_RATIO * xp.min(spans, axis=0))
    return xp.where(ok[..., None, None], change, xp.zeros_like(change)), ok


def dialled_hip(H0, hc, hs, hk, ht, rules, *, style_weight, contact_weight, trajectory_weight, probability=None,
                fits=None):
    """The generator's hip H₀ ``(B, T, 3)`` (normalised, as are the content's ``hc``, the style motion's
    ``hs``, the contact motion's ``hk`` and the trajectory motion's ``ht``) changed by the dials that
    ``rules`` (an :class:`~jaxcontact.InferenceRules`) name, each departure moving one part of the hip (see
    :mod:`jaxcontact.transfer.api`): the ``"gait"`` style dial, the ``"path"`` and ``"anchored"`` trajectory
    dials (the slow part), the ``"gait"`` and ``"timing"`` contact dials (the rest). The paper's ``"code"``
    dials leave H₀ as it is. ``probability``: a normalised hip → f_δ's contact probabilities with no gradient
    (needed by the ``"timing"`` and ``"gait"`` dials).

    Returns ``(H, gaits)``: ``gaits`` is ``{dial: ok (B,)}`` for each dial of ``rules`` that needs a gait in both
    hips (``"style"`` for the gait style dial, ``"contact"`` for the timing contact dial, which also needs one in
    the content's own hip ``hc``): whether it found one in each window and acted as it is meant to, where False
    means it left that window's gait as it is (style) or blended the two gaits out of step, its ``"gait"`` rule
    (contact)."""
    xp = array_namespace(H0)
    gaits = {}
    n = rules.slow_frames
    path, split_contact = rules.trajectory_dial in ("path", "anchored"), rules.contact_dial != "code"
    if (rules.style_dial == "gait" or rules.contact_dial == "timing") and probability is None:
        raise ValueError("the 'gait' style dial and the 'timing' contact dial read the gait through f_δ: pass probability")
    if rules.style_dial == "gait":  # the gait towards the style motion's, in H₀'s own steps
        change, gaits["style"] = style_gait(probability(H0), probability(hs), H0, hs, style_weight, n, fits)
        H0 = H0 + change
    H = H0
    if path or split_contact:
        slow0 = slow_part(H0, n)
    if path:  # the slow part, from H₀'s (or the content's) towards the trajectory motion's
        start = slow_part(hc, n) if rules.trajectory_dial == "anchored" else slow0
        H = H + (start - slow0) + _weight(xp, trajectory_weight, H0) * (slow_part(ht, n) - start)
    if split_contact:  # the rest, from H₀'s towards the contact motion's
        fast0, fastk = H0 - slow0, hk - slow_part(hk, n)
        change = _weight(xp, contact_weight, H0) * (fastk - fast0)
        if rules.contact_dial == "timing":  # the two registered in time before they are blended
            change, gaits["contact"] = in_step(probability(H0), probability(hk), fast0, fastk, contact_weight,
                                               change, fits, prob_content=probability(hc))
        H = H + change
    return H, gaits

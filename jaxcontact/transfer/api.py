"""Style transfer with three dials, on windows (a pure function) and on whole clips.

:func:`transfer` works on one window of each motion in physical units (features ``(T, J, 12)`` in cm,
hip ``(T, 3)``; T a multiple of 8, normally the manifold's window) and is a pure function of the model
and arrays: ``jax.jit`` compiles it once per shape, ``jax.vmap`` maps it over a batch of pairs, and it is
differentiable in every input, the weights included. Each weight interpolates its own code between the
content's and the other motion's (spec §4):

* ``style_weight``: z_s, level by level, between the content and ``style``;
* ``contact_weight``: z_ct between the content and ``contact`` (default: the style motion, as the paper's
  G_ssc takes the style motion's contact timing);
* ``trajectory_weight``: z_tj between the content and ``trajectory`` (default: the style motion).

Those are the paper's rules, ``model.trajectory_dial == "code"`` and ``model.contact_dial == "code"``. The
paper says trajectory interpolation keeps the content's contact timing; with the bundled generator it
does not (its output takes the trajectory motion's timing, and some of its style, with its path), and its
contact code carries some of the contact motion's style. Two departures (see
:func:`jaxcontact.transfer.departures`) split the hip signal instead, into its slow part, the centred
moving average over ``model.slow_frames`` frames (:func:`slow_part`, about one gait cycle), and the rest,
the gait riding on it (each step's surge, sway and turn: what f_δ reads the contacts from). The generator
runs with that dial's weight at 0, giving the hip H₀ and the latent z, and the weight then moves one part
of the hip alone, towards the trajectory motion's h_t or the contact motion's h_k:

* ``model.trajectory_dial == "path"``:  H = H₀ + w_tj·(slow(h_t) − slow(H₀));
* ``model.contact_dial == "gait"``:  H = H₀ + w_ct·(fast(h_k) − fast(H₀)), fast(h) = h − slow(h);

both at once add both terms; the result is decoded as D(z, H), so the manifold decodes legs that agree with
the new hip while z, and with it the style, stays the one the codes gave.

All weights 0 is G_ccc (the content through the generator); ``style_weight=1`` alone is the paper's style
transfer G_scc. The result is decoded through the frozen manifold: D(z, H).

:func:`transfer_clip` does the same on clips of any length: the content is cut into half-overlapping
windows of the manifold's length that are cross-faded back together; window k of the content is paired
with window k of each other motion, and an other motion with fewer windows is cycled (window k mod n), so
the output always has the content's length.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..core.batching import crossfade, window_starts
from ..nn.generator import TIME_FACTOR
from .model import TransferModel, contact_code, decode_motion, generate, style_codes, trajectory_code

__all__ = ["Transferred", "transfer", "transfer_clip", "check_weight", "lerp_codes", "lock_output_feet", "slow_part"]


class Transferred(NamedTuple):
    """The transferred window: physical ``features (..., T, J, 12)`` and ``hip (..., T, 3)``, and the
    generator's latent ``z``."""

    features: jax.Array
    hip: jax.Array
    z: jax.Array


def check_weight(name: str, w) -> None:
    """A concrete weight outside [0, 1] is an error (traced weights are not checked)."""
    if isinstance(w, (int, float, np.floating, np.integer)) and not 0.0 <= float(w) <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {w}")


def lerp_codes(a, b, w):
    """``(1 − w)·a + w·b`` over matching pytrees of codes."""
    return jax.tree_util.tree_map(lambda x, y: (1.0 - w) * x + w * y, a, b)


def slow_part(hip, frames: int):
    """The centred moving average of ``hip (..., T, C)`` over ``frames`` (odd) frames along T, the ends
    mirrored (frame −k is frame k, frame T−1+k is frame T−1−k); T must exceed ``frames // 2``."""
    h = jnp.asarray(hip)
    p = frames // 2
    T = h.shape[-2]
    if T <= p:
        raise ValueError(f"a {frames}-frame moving average needs more than {p} frames, got {T}")
    padded = jnp.concatenate([jnp.flip(h[..., 1 : p + 1, :], -2), h, jnp.flip(h[..., T - 1 - p : T - 1, :], -2)], axis=-2)
    c = jnp.cumsum(padded, axis=-2)
    c = jnp.concatenate([jnp.zeros_like(c[..., :1, :]), c], axis=-2)
    return (c[..., frames:, :] - c[..., :-frames, :]) / frames


def _normalised(model: TransferModel, motion):
    features, hip = motion
    m = model.manifold
    f = jnp.asarray(features)
    h = jnp.asarray(hip)
    J = m.num_joints
    if f.ndim != 3 or f.shape[1:] != (J, 12):
        raise ValueError(f"a motion window's features must be (T, {J}, 12) for this model, got {f.shape}")
    if h.shape != (f.shape[0], 3):
        raise ValueError(f"a motion window's hip must be ({f.shape[0]}, 3), got {h.shape}")
    if f.shape[0] % TIME_FACTOR:
        raise ValueError(f"windows must have a multiple of {TIME_FACTOR} frames, got {f.shape[0]}")
    return ((f - m.feature_mean) / m.feature_std)[None], (h / m.hip_std)[None]


def transfer(model: TransferModel, content, style, contact=None, trajectory=None, *, style_weight=1.0,
             contact_weight=0.0, trajectory_weight=0.0) -> Transferred:
    """One window of style transfer with dials; each motion is a ``(features (T, J, 12), hip (T, 3))`` pair
    of physical arrays of the same T. See the module docstring."""
    for name, w in (("style_weight", style_weight), ("contact_weight", contact_weight),
                    ("trajectory_weight", trajectory_weight)):
        check_weight(name, w)
    contact = style if contact is None else contact
    trajectory = style if trajectory is None else trajectory
    xc, hc = _normalised(model, content)
    xs, _ = _normalised(model, style)
    xk, hk = _normalised(model, contact)
    _, ht = _normalised(model, trajectory)
    path, gait = model.trajectory_dial == "path", model.contact_dial == "gait"
    z_s = lerp_codes(style_codes(model, xc), style_codes(model, xs), style_weight)
    z_ct = contact_code(model, xc) if gait else lerp_codes(contact_code(model, xc), contact_code(model, xk), contact_weight)
    if path:
        z_tj, base = trajectory_code(model, hc), hc
    else:
        z_tj = lerp_codes(trajectory_code(model, hc), trajectory_code(model, ht), trajectory_weight)
        base = lerp_codes(hc, ht, trajectory_weight)
    H0, z = generate(model, z_s, z_ct, z_tj, hip_base=base)
    H = H0
    if path or gait:
        n = model.slow_frames
        slow0 = slow_part(H0, n)
        if path:  # the slow part, from H₀'s towards the trajectory motion's
            H = H + trajectory_weight * (slow_part(ht, n) - slow0)
        if gait:  # the rest, from H₀'s towards the contact motion's
            H = H + contact_weight * ((hk - slow_part(hk, n)) - (H0 - slow0))
    y = decode_motion(model, z, H)[0]
    m = model.manifold
    return Transferred(y * m.feature_std + m.feature_mean, H[0] * m.hip_std, z[0])


_transfer_jit = jax.jit(transfer)


def _windows(features, hip, T):
    F = len(hip)
    if F < T:
        return None
    return [(s, (features[s : s + T], hip[s : s + T])) for s in window_starts(F, T)]


def transfer_clip(model: TransferModel, content, style, contact=None, trajectory=None, *, style_weight=1.0,
                  contact_weight=0.0, trajectory_weight=0.0):
    """Whole clips: each motion a ``(features (F, J, 12), hip (F, 3))`` pair (a :class:`~jaxcontact.Clip`'s
    ``features`` and ``hip``) of at least one window → ``(features (F_c, J, 12), hip (F_c, 3))`` as numpy,
    with F_c the content's length (see the module docstring for how the windows are paired)."""
    T = model.window
    for name, w in (("style_weight", style_weight), ("contact_weight", contact_weight),
                    ("trajectory_weight", trajectory_weight)):
        if not isinstance(w, (int, float, np.floating, np.integer)):
            raise TypeError(f"{name} must be a number, got {type(w).__name__}")
        check_weight(name, w)
    motions = {"content": content, "style": style, "contact": contact if contact is not None else style,
               "trajectory": trajectory if trajectory is not None else style}
    wins = {}
    for name, (f, h) in motions.items():
        f, h = np.asarray(f, np.float32), np.asarray(h, np.float32)
        if len(f) != len(h):
            raise ValueError(f"the {name} motion has {len(f)} frames of features but {len(h)} of hip")
        w = _windows(f, h, T)
        if w is None:
            raise ValueError(f"the {name} motion has {len(h)} frames, fewer than the model's {T}-frame window")
        wins[name] = w
    # plain floats: traced (one program for every value), as a user's jax.jit(transfer) sees them
    weights = dict(style_weight=float(style_weight), contact_weight=float(contact_weight),
                   trajectory_weight=float(trajectory_weight))
    feats, hips = [], []
    for k, (s, cw) in enumerate(wins["content"]):
        pick = {n: wins[n][k % len(wins[n])][1] for n in ("style", "contact", "trajectory")}
        out = _transfer_jit(model, cw, pick["style"], pick["contact"], pick["trajectory"], **weights)
        feats.append((s, np.asarray(out.features)))
        hips.append((s, np.asarray(out.hip)))
    F = len(np.asarray(content[1]))
    return crossfade(F, T, feats, axis=-3), crossfade(F, T, hips, axis=-2)


def lock_output_feet(model: TransferModel, clip, motion, hip):
    """The feet of ``motion`` (an output decoded from ``clip``'s start, on its prepared skeleton and in its
    units, as :func:`jaxcontact.manifold.decoded_motion` gives it) locked by IK on f_δ of its hip signal
    ``hip (F, 3)`` with the footlock defaults: what ``jaxcontact transfer --lock-feet`` writes (a post-process
    the paper compares against, not its method)."""
    from ..fdelta import predict
    from ..representation.footlock import RADIUS_CM, lock_motion

    held = np.asarray(predict(model.fdelta, np.asarray(hip, np.float32)))
    return lock_motion(motion, clip.profile.foot_indices(motion.skeleton), held, radius=RADIUS_CM / clip.profile.scale)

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

Those are the paper's rules, ``model.rules.trajectory_dial == "code"`` and ``model.rules.contact_dial == "code"``. The
paper says trajectory interpolation keeps the content's contact timing; with the bundled generator it
does not (its output takes the trajectory motion's timing, and some of its style, with its path), and its
contact code carries some of the contact motion's style. Two departures (see
:func:`jaxcontact.transfer.departures`) split the hip signal instead, into its slow part, the centred
moving average over ``model.rules.slow_frames`` frames (:func:`slow_part`, about one gait cycle), and the rest,
the gait riding on it (each step's surge, sway and turn: what f_δ reads the contacts from). The generator
runs with that dial's weight at 0, giving the hip H₀ and the latent z, and the weight then moves one part
of the hip alone, towards the trajectory motion's h_t or the contact motion's h_k:

* ``model.rules.trajectory_dial == "path"``:  H = H₀ + w_tj·(slow(h_t) − slow(H₀));
* ``model.rules.trajectory_dial == "anchored"``:  H = H₀ − slow(H₀) + (1 − w_tj)·slow(h_c) + w_tj·slow(h_t), the slow
  part starting from the content's own, so that the output keeps the content's path at w_tj = 0 (with
  ``"path"`` it keeps the generator's, which drifts from the content's over a whole clip);
* ``model.rules.contact_dial == "gait"``:  H = H₀ + w_ct·(fast(h_k) − fast(H₀)), fast(h) = h − slow(h);
* ``model.rules.contact_dial == "timing"``:
  H = H₀ + (1 − w_ct)·R(fast(H₀), φ₀→φ*) + w_ct·R(fast(h_k), φ_k→φ*) − fast(H₀),
  the two gaits registered in time before they are blended: R(g, φ→φ*) re-times gait g of phase φ to the
  phase φ* = (1 − w_ct)·φ₀ + w_ct·φ_k (:func:`retime`). Each phase is a steady gait cycle fitted to f_δ's
  contacts of that hip over the window (:func:`gait_phase`), the contact motion's moved by whole cycles to
  within half a cycle of H₀'s. At w_ct = 0 and 1 this is the ``"gait"`` rule; in between the steps fall at
  times between the two motions' and one gait is blended with the other in step, where ``"gait"`` lays one
  on the other out of step. A window where either hip shows no alternating steps, or less than one cycle of
  them, takes the ``"gait"`` rule.

both at once add both terms; the result is decoded as D(z, H), so the manifold decodes legs that agree with
the new hip while z, and with it the style, stays the one the codes gave.

``model.rules.style_dial == "gait"`` (a departure; ``"code"``, the paper's rule, moves z_s alone) moves the gait with
the style weight too, before the other dials: H₀ ← H₀ + c − slow(c), c = w_s·(R(fast(h_s), φ_s→φ₀) − fast(H₀)),
the style motion's gait re-timed into H₀'s own steps (its phase moved by whole cycles to within half a cycle of
H₀'s), so that the contacts keep the content's timing, and re-centred so that it adds no path. Much of a
walking style is in the hip (an elderly walk's bob and sway), which the style codes alone leave with the
content. A window where either hip shows no alternating steps, or less than a cycle of them, or where one
gait's strides are more than :data:`STYLE_GAIT_MAX_CADENCE_RATIO` times as frequent as the other's (a walk's
onto a run), is left as it is.

All weights 0 is G_ccc (the content through the generator); ``style_weight=1`` alone is the paper's style
transfer G_scc. The result is decoded through the frozen manifold: D(z, H).

``model.rules.content_detail = d > 0`` (a departure; 0 is the paper's rule) adds back what the manifold cannot
represent of the content window, its detail x_c − D(μ(x_c, h_c), h_c) (μ the frozen encoder's posterior mean;
normalised units): the output is D(z, H) + d·(1 − w_ct)·(x_c − D(μ(x_c, h_c), h_c)). The ``cpu`` manifold smooths
rare, fast movements away even on its training takes (a kick keeps about a third of its reach through it:
``experiments/manifold_ceiling.py``); the detail carries them through, while the style's change, D(z, H) less the
content's projection, stays the generator's. It is scaled down by the contact weight, as its steps are the
content's.

``model.rules.style_limbs = "walking"`` (a departure; ``"always"`` is the paper's rule): in a window where the
content does not walk (:func:`jaxcontact.transfer.hip_parts.walks`: a steady gait in f_δ's contacts of its hip,
travelling at least ``WALK_MIN_SPEED``), the arms and legs (every body part but the spine, :func:`limb_joints`)
keep the content's own features, and the spine and head keep the content's motion in the output's mean pose (the
content's features plus the window's mean difference from the output's), so that a kick, a punch or a bow keeps
what it does and the style shows in the posture; the windows are cross-faded as any others.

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
from ..core.bodyparts import PART_NAMES, body_graph
from ..core.profiles import get_profile
from ..fdelta import model as fdm
from ..nn.generator import TIME_FACTOR
from .hip_parts import (GAIT_PERIODS, STYLE_GAIT_MAX_CADENCE_RATIO, TIMING_MIN_AMPLITUDE, dialled_hip, gait_phase,
                        retime, sinusoid_fits, slow_part, walks)
from .model import TransferModel, contact_code, decode_motion, encode_mean, generate, style_codes, trajectory_code

__all__ = ["Transferred", "transfer", "transfer_clip", "check_weight", "lerp_codes", "lock_output_feet", "content_detail",
           "limb_joints", "leg_joints", "slow_part",
           "gait_phase", "retime", "sinusoid_fits", "GAIT_PERIODS", "TIMING_MIN_AMPLITUDE", "STYLE_GAIT_MAX_CADENCE_RATIO"]


class Transferred(NamedTuple):
    """The transferred window: physical ``features (..., T, J, 12)`` and ``hip (..., T, 3)``, and the
    generator's latent ``z``."""

    features: jax.Array
    hip: jax.Array
    z: jax.Array


_NUMBER = (int, float, np.floating, np.integer)  # a concrete weight (not an array or a tracer)


def check_weight(name: str, w) -> None:
    """A concrete weight outside [0, 1] is an error (traced weights are not checked)."""
    if isinstance(w, _NUMBER) and not 0.0 <= float(w) <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {w}")


def _checked_weights(numbers_only: bool, **weights) -> dict:
    """The three dial weights by name, each checked with :func:`check_weight`; with ``numbers_only`` an
    array or a tracer is refused too (whole clips are cut into windows in Python)."""
    for name, w in weights.items():
        if numbers_only and not isinstance(w, _NUMBER):
            raise TypeError(f"{name} must be a number, got {type(w).__name__}")
        check_weight(name, w)
    return weights


def lerp_codes(a, b, w):
    """``(1 − w)·a + w·b`` over matching pytrees of codes."""
    return jax.tree_util.tree_map(lambda x, y: (1.0 - w) * x + w * y, a, b)


def _probability(model: TransferModel):
    """A normalised hip ``(B, T, 3)`` → f_δ's contact probabilities, with no gradient through them: what the
    dials that read a gait (:mod:`jaxcontact.transfer.hip_parts`) are given."""
    std = jnp.asarray(model.manifold.hip_std)
    return lambda h: jax.lax.stop_gradient(fdm.probability(model.fdelta, h * std))


def _normalised(model: TransferModel, motion, role: str, frames: int | None = None):
    features, hip = motion
    m = model.manifold
    f = jnp.asarray(features)
    h = jnp.asarray(hip)
    J = m.num_joints
    if f.ndim != 3 or f.shape[1:] != (J, 12):
        raise ValueError(f"the {role} window's features must be (T, {J}, 12) for this model, got {f.shape}")
    if h.shape != (f.shape[0], 3):
        raise ValueError(f"the {role} window's hip must be ({f.shape[0]}, 3), got {h.shape}")
    if f.shape[0] % TIME_FACTOR:
        raise ValueError(f"windows must have a multiple of {TIME_FACTOR} frames, got {f.shape[0]} ({role})")
    if frames is not None and f.shape[0] != frames:
        raise ValueError(f"the {role} window has {f.shape[0]} frames, the content window {frames}: transfer takes "
                         "windows of one length (transfer_clip pairs clips of any lengths)")
    return m.feature_norm.normalize(f)[None], (h / m.hip_std)[None]


def transfer(model: TransferModel, content, style, contact=None, trajectory=None, *, style_weight=1.0,
             contact_weight=0.0, trajectory_weight=0.0) -> Transferred:
    """One window of style transfer with dials; each motion is a ``(features (T, J, 12), hip (T, 3))`` pair
    of physical arrays of the same T. See the module docstring.

    It compiles itself, once per model configuration and window length (the weights are arguments, not
    constants): called eagerly, op by op, the bundled generator's transfer took 0.66 s a call after a first
    call of 23 s, compiled 16–18 ms after 5.5 s (2 cores). Under an outer ``jit``, ``vmap`` or ``grad`` it is inlined."""
    weights = _checked_weights(False, style_weight=style_weight, contact_weight=contact_weight,
                               trajectory_weight=trajectory_weight)
    # the program transfer_clip runs (it also returns where a dial found no gait): one compilation for both
    return _transfer_jit(model, content, style, contact, trajectory, **weights)[0]


def _transfer(model: TransferModel, content, style, contact, trajectory, *, style_weight, contact_weight,
              trajectory_weight) -> tuple[Transferred, dict]:
    """The window's transfer and, per dial of the rules that needs a gait, whether it found one (see
    :func:`transfer_clip`)."""
    contact = style if contact is None else contact
    trajectory = style if trajectory is None else trajectory
    xc, hc = _normalised(model, content, "content")
    T = xc.shape[1]
    xs, hs = _normalised(model, style, "style", T)
    xk, hk = _normalised(model, contact, "contact", T)
    _, ht = _normalised(model, trajectory, "trajectory", T)
    path, split_contact = model.rules.trajectory_dial in ("path", "anchored"), model.rules.contact_dial != "code"
    z_s = lerp_codes(style_codes(model, xc), style_codes(model, xs), style_weight)
    if split_contact:
        z_ct = contact_code(model, xc)
    else:
        z_ct = lerp_codes(contact_code(model, xc), contact_code(model, xk), contact_weight)
    if path:
        z_tj, base = trajectory_code(model, hc), hc
    else:
        z_tj = lerp_codes(trajectory_code(model, hc), trajectory_code(model, ht), trajectory_weight)
        base = lerp_codes(hc, ht, trajectory_weight)
    H0, z = generate(model, z_s, z_ct, z_tj, hip_base=base)
    H, gaits = dialled_hip(H0, hc, hs, hk, ht, model.rules, style_weight=style_weight, contact_weight=contact_weight,
                           trajectory_weight=trajectory_weight, probability=_probability(model))
    y = decode_motion(model, z, H)[0]
    m = model.manifold
    if model.rules.content_detail:
        detail = content_detail(model, xc, hc)[0]
        if model.rules.detail_legs != "all":  # the legs' fast movement (their gait) left to the generator
            legs = jnp.asarray(leg_joints(model))[:, None]
            kept = (slow_part(detail.reshape(T, -1), model.rules.slow_frames).reshape(detail.shape)
                    if model.rules.detail_legs == "slow" else jnp.zeros_like(detail))
            detail = jnp.where(legs, kept, detail)
        y = y + model.rules.content_detail * (1.0 - contact_weight) * detail
    if model.rules.style_limbs == "walking":  # where the content does not walk, its own arms and legs
        gaits["limbs"] = walks(_probability(model)(hc), hc * m.hip_std)
        limbs = jnp.asarray(limb_joints(model))[:, None]
        posture = xc[0] + jnp.mean(y - xc[0], axis=0)  # the content's motion in the output's mean pose
        y = jnp.where(gaits["limbs"][0], y, jnp.where(limbs, xc[0], posture))
    out = Transferred(m.feature_norm.denormalize(y), H[0] * m.hip_std, z[0])
    return out, {k: v[0] for k, v in gaits.items()}


_transfer_jit = jax.jit(_transfer)


def _part_joints(model: TransferModel, parts) -> np.ndarray:
    """``(J,)`` bool: the joints of the model's skeleton in the body parts named ``parts``."""
    m = model.manifold
    index = [PART_NAMES.index(p) for p in parts]
    return np.array([p in index for p in body_graph(m.skeleton, get_profile(m.profile)).joint_part])


def limb_joints(model: TransferModel) -> np.ndarray:
    """``(J,)`` bool: the joints of the arms and legs (every body part but the spine) of the model's skeleton."""
    return _part_joints(model, [p for p in PART_NAMES if p != "spine"])


def leg_joints(model: TransferModel) -> np.ndarray:
    """``(J,)`` bool: the joints of the two legs of the model's skeleton (the hip joint is the spine's)."""
    return _part_joints(model, ("left_leg", "right_leg"))


def content_detail(model: TransferModel, x, h):
    """What the frozen manifold leaves out of normalised windows ``x (B, T, J, 12)`` along their hips ``h
    (B, T, 3)``: x − D(μ(x, h), h), in the same units."""
    return x - decode_motion(model, encode_mean(model, x, h), h)


def _windows(features, hip, T):
    F = len(hip)
    if F < T:
        return None
    return [(s, (features[s : s + T], hip[s : s + T])) for s in window_starts(F, T)]


def transfer_clip(model: TransferModel, content, style, contact=None, trajectory=None, *, style_weight=1.0,
                  contact_weight=0.0, trajectory_weight=0.0, with_gaits: bool = False):
    """Whole clips: each motion a ``(features (F, J, 12), hip (F, 3))`` pair (a :class:`~jaxcontact.Clip`'s
    ``features`` and ``hip``) of at least one window → ``(features (F_c, J, 12), hip (F_c, 3))`` as numpy,
    with F_c the content's length (see the module docstring for how the windows are paired).

    ``with_gaits``: also return, for each dial of the model's rules that needs a gait in both hips
    (:func:`jaxcontact.transfer.hip_parts.dialled_hip`), ``{dial: [(start, stop, found), ...]}``, one entry
    per content window (frames at 30 fps): whether the dial found a gait there and acted as meant."""
    T = model.window
    # plain floats: traced (one program for every value), as a user's jax.jit(transfer) sees them
    weights = {name: float(w) for name, w in _checked_weights(True, style_weight=style_weight, contact_weight=contact_weight,
                                                               trajectory_weight=trajectory_weight).items()}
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
    feats, hips, gaits = [], [], {}
    for k, (s, cw) in enumerate(wins["content"]):
        pick = {n: wins[n][k % len(wins[n])][1] for n in ("style", "contact", "trajectory")}
        out, found = _transfer_jit(model, cw, pick["style"], pick["contact"], pick["trajectory"], **weights)
        feats.append((s, np.asarray(out.features)))
        hips.append((s, np.asarray(out.hip)))
        for dial, ok in found.items():
            gaits.setdefault(dial, []).append((int(s), int(s) + T, bool(ok)))
    F = len(np.asarray(content[1]))
    result = crossfade(F, T, feats, axis=-3), crossfade(F, T, hips, axis=-2)
    return (*result, gaits) if with_gaits else result


def lock_output_feet(model: TransferModel, clip, motion, hip):
    """The feet of ``motion`` (an output decoded from ``clip``'s start, on its prepared skeleton and in its
    units, as :func:`jaxcontact.manifold.decoded_motion` gives it) locked by IK on f_δ of its hip signal
    ``hip (F, 3)`` with the footlock defaults: what ``jaxcontact transfer --lock-feet`` writes (a post-process
    the paper compares against, not its method)."""
    from ..fdelta import predict
    from ..representation.footlock import lock_profile_motion

    held = np.asarray(predict(model.fdelta, np.asarray(hip, np.float32)))
    return lock_profile_motion(motion, clip.profile, held)

"""Contact editing judged on the animation's own feet: soft contact labels of the decoded animation,
differentiable in the hip.

The paper's Eq. 6 asks f_δ of the edited hip ĥ for the pattern; the manifold then decodes D(z, ĥ) with the
clip's own latents, and its feet need not do what f_δ reads off ĥ (an added swing in a long stance: f_δ says
the foot lifts, the decoded foot stays down). This module puts the written animation in the objective:

    ĥ → D(z, ĥ) (the clip's own latents, windows cross-faded) → reconstruction → FK → foot joints
      → soft Eq. 2 labels c̃(ĥ) ∈ [0, 1]   (:func:`soft_foot_contacts`)

and solves, over the same smooth hip changes as :func:`jaxcontact.control.edit_hip` (impulses every few
frames through a Gaussian, in units of the hip's std) *and* a change Δz of each window's latent,

    min  Σ miss(ĥ, z + Δz) + λ ‖path(ĥ, z + Δz) − path_ref‖² + μ Σ slide(ĥ, z + Δz) + σ ‖δ‖² + ρ ‖Δz‖²,

``miss`` being −log c̃ on the pattern's stance frames (a cross-entropy, whose gradient stays where the foot
moves far faster than the rule's threshold; (1 − c̃)² before 2026-12-24, ``stance="squared"``, saturated there)
and, on its swing frames, the squared soft "ankle or toe low" (a swing must lift the foot: Eq. 2 also reads a
foot sliding fast along the floor as off it, and an earlier form of this objective, ‖c̃ − c_t‖², realised
added steps that way, with the feet skating 1.9× the input's),

on the frames near the requested events only (:func:`edit_weight`), from a start ĥ₀ (the Eq. 6
solution), with Adam for a fixed number of steps. ``path`` is the ground path of the decoded animation's root,
``path_ref`` the input's (:func:`path_reference`; ``path="written"``, an option since 2026-12-24), or
(``path="hip"``, the default) the integrated hip proj(ĥ) against proj(h): the written root follows the decoded
features, not ĥ alone, and strayed 4.6–10 cm from the input's while proj(ĥ) stayed within 1 cm. ``slide``
is each foot joint's horizontal step at every frame weighted as the foot skating Fv weighs it (near the floor:
:func:`~jaxcontact.representation.features.foot_slide`), μ = 0 before 2026-12-24. The hip alone does not
suffice: solved over ĥ only (Levenberg–Marquardt), an added swing in a long stance stayed on the ground in
each of three validation walks, the decoder's legs following the latent more than the hip
(``experiments/results/control/edit-events/``). The labels the written animation is judged by are the hard
rule of :func:`jaxcontact.representation.contacts.foot_contacts`; the soft labels approach it as their
widths shrink (a test compares them). Changing z is a departure from the paper, whose Eq. 6 edits the hip
alone and keeps the clip's latent.
"""

from __future__ import annotations

import math
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ..core.checks import check_choice
from ..fdelta.model import ContactModel
from ..manifold.model import ManifoldModel, animate
from ..representation.contacts import EPS_H, EPS_V, foot_rest_heights
from ..representation.features import FLOOR_SOFTNESS, foot_slide, integrate_hip, next_diff, soft_min
from .edit import change_basis, decode_latents, knots, window_latents

__all__ = ["SOFT_WIDTH_V", "SOFT_WIDTH_H", "FEET_STEPS", "FEET_LEARNING_RATE", "FEET_LATENT_WEIGHT", "FEET_PATH_WEIGHT",
           "FEET_STANCE_LOSS", "FEET_STANCE_LOSSES", "FEET_SWING_LOSS", "FEET_SWING_LOSSES", "FEET_SWING_WEIGHT", "FEET_OTHER_SWINGS_WEIGHT", "check_swing", "swing_miss", "FEET_SKATING_WEIGHT", "FEET_PATH", "FEET_PATHS", "FEET_FLOOR", "FEET_FLOORS", "FEET_OTHER_EDITS", "FEET_PAUSED_EDITS", "FEET_FRAMES", "FEET_FRAMES_CHOICES", "check_frames", "FeetState", "check_stance",
           "check_path", "check_floor",
           "stance_miss", "path_reference",
           "soft_foot_tests", "soft_foot_contacts", "rest_heights", "window_latents", "decode_latents", "feet_init", "feet_steps", "edit_weight",
           "feet_result"]

SOFT_WIDTH_V = 0.35  # the speed test's width, in log(cm² per frame): e^0.35 ≈ 1.4× the threshold moves σ by 0.73
SOFT_WIDTH_H = 1.0  # the height test's width, cm


def _legs_or(c):
    """Per-joint soft values ``(..., F, 4)`` (left ankle, toe, right ankle, toe) → per leg ``(..., F, 2)``,
    "ankle or toe" as 1 − (1 − a)(1 − t)."""
    return jnp.stack([1 - (1 - c[..., 0]) * (1 - c[..., 1]), 1 - (1 - c[..., 2]) * (1 - c[..., 3])], axis=-1)


def soft_foot_tests(positions, feet, eps_v=EPS_V, eps_h=EPS_H, width_v=SOFT_WIDTH_V, width_h=SOFT_WIDTH_H, rest=None):
    """The two tests of Eq. 2 per foot joint, soft: ``(slow, low)``, each ``(..., F, 4)`` in [0, 1]: the
    squared displacement to the next frame below ``eps_v`` (a logistic in log space) and the height above the
    joint's rest height below ``eps_h`` (a logistic in cm): the joint's soft minimum over the clip's frames, as
    the hard rule takes it, or ``rest (4,)`` given (:func:`rest_heights`), which the solve cannot move."""
    slow, low = _soft_logits(positions, feet, eps_v, eps_h, width_v, width_h, rest)
    return jax.nn.sigmoid(slow), jax.nn.sigmoid(low)


def _soft_logits(positions, feet, eps_v, eps_h, width_v, width_h, rest):
    """The logits of :func:`soft_foot_tests`' two tests, ``(slow, low)``, each ``(..., F, 4)``."""
    p = jnp.asarray(positions)[..., jnp.asarray(feet), :]  # (..., F, 4, 3)
    d = next_diff(p, axis=-3)
    sq = jnp.sum(d * d, axis=-1)
    h = p[..., 1]
    h = h - (soft_min(jnp.moveaxis(h, -2, -1), FLOOR_SOFTNESS, axis=-1)[..., None, :] if rest is None
             else jnp.asarray(rest, h.dtype))
    return (math.log(eps_v) - jnp.log(sq + 1e-6)) / width_v, (eps_h - h) / width_h


def soft_foot_contacts(positions, feet, eps_v=EPS_V, eps_h=EPS_H, width_v=SOFT_WIDTH_V, width_h=SOFT_WIDTH_H):
    """Soft contact labels ``(..., F, 2)`` in [0, 1] of global positions ``(..., F, J, 3)`` (cm, 30 fps):
    the rule of :func:`~jaxcontact.representation.contacts.foot_contacts` (squared displacement below
    ``eps_v``, height above the joint's soft-min rest height below ``eps_h``, ankle or toe) with each test a
    logistic of its margin (:func:`soft_foot_tests`) and the "or" as 1 − (1 − a)(1 − t)."""
    slow, low = soft_foot_tests(positions, feet, eps_v, eps_h, width_v, width_h)
    return _legs_or(slow * low)


FEET_STEPS = 400  # Adam steps of the feet objective, most edits stopping earlier at a judgement (chosen on 8 validation
# walks with the feet stop, experiments/edit_events.py: one added step 8/8 walks against 6/8 at 200, two 8/8 against 6/8,
# switched legs 7/8 either way)
FEET_STEPS_PAUSED = 400  # ... for an edit that pauses the walk (a removed step: 3 of 4 validation walks, 2 of 4 at 200)
FEET_LEARNING_RATE = 0.1
FEET_LATENT_WEIGHT = 1e-3  # ρ: the weight of ‖Δz‖² (Δz per window, in the latent's own units)
# λ of the feet objective's path term (Eq. 6's is 1e-3): chosen on 8 validation walks, switched legs and two added
# steps, among 1e-3, 1e-2, 0.1 (experiments/results/control/edit-events/val-*-feet-lam-*/): at 0.1 the legs switched
# on 6 walks (4 at 1e-3), two steps were added on 6 (6), and the largest path error fell 15.6 → 10.5 cm and 12.8 → 7.3 cm
FEET_PATH_WEIGHT = 0.1
# the stance frames' term: "log", −log c̃ (a cross-entropy; its gradient stays where the foot moves far faster than
# ε_v), or "squared", (1 − c̃)² (before 2026-12-24), whose logistic saturates there: a removed step's foot sliding
# 8–10 cm a frame along the floor gave it no gradient (experiments/results/control/remove-step-study/)
FEET_STANCE_LOSSES = ("log", "squared")
FEET_STANCE_LOSS = "log"
# the swing frames' term: "squared", the squared soft "ankle or toe low", 1 − (1 − l_a)(1 − l_t), or "log", −log of
# "both lifted", −log((1 − l_a)(1 − l_t)) = softplus of each joint's height logit. The squared form saturates where
# the foot is planted: 5 cm under the margin each l is 0.993 and the term's slope in either joint's height is about
# 5e-5 a cm (the product of the two joints' logistic slopes), so a swing asked of a planted foot barely moves it;
# the log form's slope there is 1/width a cm per joint
FEET_SWING_LOSSES = ("squared", "log")
FEET_SWING_LOSS = "squared"
FEET_SWING_WEIGHT = 1.0  # the swing frames' term's weight against the stance frames' (1: the two weighed alike)
FEET_OTHER_SWINGS_WEIGHT = 1.0  # with frames "all", the weight of the swing term on the walk's other swings (those
# no requested event is near): at 1 with a swing weight of 10 near the events, the walk's own swings rose a median
# 8.6 cm higher than the input's on 8 validation walks (5.4 cm at 1 and 1)
# the path term's path: "hip", the integrated hip proj(ĥ) against proj(h), or "written", the decoded animation's
# root on the ground against the input's (path_reference). On 8 validation walks with one added step "written" kept
# every walk's path within 5 cm (3 of 8 with "hip") and realised as many, with the feet skating more (4 walks within
# 1.3x the input's Fv against 5); "hip" stays the default of feet_settings "default", "written" is that of
# FEET_ADDED_STEPS and FEET_OTHER_EDITS below (validated for added steps and switched legs)
# (experiments/results/control/edit-events/val-add-steps-1-*feet-path-written*/)
FEET_PATHS = ("hip", "written")
FEET_PATH = "hip"
FEET_SKATING_WEIGHT = 0.0  # μ: the weight of the feet's slide summed over frames and foot joints (cm a frame)
# what the height test measures from: "own", each foot joint's soft minimum over the decoded frames, which the solve
# moves (a foot pushed through the floor on one frame lifts every other frame off it: with one added step the written
# floor fell a median 1.8 cm on 8 validation walks, and judged from the input's rest heights the step was there on 2 of
# them, against 8 by the written animation's own), or "kept", the input's rest heights, fixed, with a foot below them
# and a stance foot above them penalised (rest_heights; feet_steps(rest=)): 0 of those 8 by either judgement. "own"
# stays the default of feet_settings "default", its results judged both ways (EditResult.realised_on_input_rest) and
# for the floor (EditResult.floor_kept); every by-edit setting below keeps the floor
# the frames the feet objective asks: "events", those within 15 frames of a requested event (edit_weight), "all",
# every frame for the whole pattern (the stance-share solve of jaxcontact.project_motion asks that, with a kept floor),
# or "stances", every stance frame and the swing frames near a requested event (the walk's other swings left as the
# decoder makes them: asked of every frame, the swing term lifted each of them higher than the input's)
FEET_FRAMES_CHOICES = ("events", "all", "stances")
FEET_FRAMES = "events"
FEET_FLOORS = ("own", "kept")
FEET_PLANT_WEIGHT = 1.0  # with a kept floor, the weight of a stance foot's height above its rest height (per cm²)
FEET_FLOOR = "own"
# the settings of a pattern that only adds steps (adds_steps): chosen on the first 8 validation walks, judged as a
# viewer sees the edit (every requested event in the labels and from the input's floor, every asked swing lifting the
# foot: EditResult.holds): one added step holds on 8 of them, two on 7, against 2 and 1 with the settings above, the
# walk's own swings a median 0.6 cm higher than the input's (experiments/results/control/edit-events/val-add-steps-*-
# …-feet-other-swings-0.1-feet-stop-lifted/ against val-add-steps-*-feet-stop-holds/; docs/control.md, "Added steps a
# viewer sees"). The settings above stay for every other pattern: with these, removed steps and switched legs held on
# 5 of 8 validation walks each, where the settings above realised 8 of 8 by the labels
FEET_DEFAULTS = {"feet_stance": FEET_STANCE_LOSS, "feet_path": FEET_PATH, "feet_floor": FEET_FLOOR,
                 "feet_swing": FEET_SWING_LOSS, "feet_frames": FEET_FRAMES, "feet_swing_weight": FEET_SWING_WEIGHT,
                 "feet_other_swings": FEET_OTHER_SWINGS_WEIGHT}  # the settings above, by edit_motion's argument names
FEET_SETTINGS = ("by-edit", "default")  # edit_motion(feet_settings=): FEET_ADDED_STEPS where the pattern only adds
# steps, FEET_PAUSED_EDITS where the walk pauses, FEET_OTHER_EDITS elsewhere (the default); or the settings above for
# every pattern
FEET_ADDED_STEPS = {"feet_stance": "log", "feet_path": "written", "feet_floor": "kept", "feet_swing": "log",
                    "feet_frames": "all", "feet_swing_weight": 10.0, "feet_other_swings": 0.1}
# the settings where the walk pauses (a removed step: control.pause_frames) and of every other pattern (switched legs,
# shifted timing, a pattern that does more than add steps): FEET_DEFAULTS with the input's floor kept, and for the
# other patterns also the written root's path and the log swing term. Judged with the floor condition
# (EditResult.holds), FEET_DEFAULTS keep no walk's floor (a foot joint rests 1.2-4.4 cm below the input's on each
# of 8 validation walks with switched legs). Chosen on those 8 walks, by the walks that hold with the path within 5 cm
# frame by frame (experiments/results/control/edit-events/val-*-floor/; docs/control.md, "No foot through the floor"):
# a removed step holds on 7 with the kept floor (6 with the written path as well; its path is judged by the route);
# switched legs on 6 with the kept floor (0 of them within 5 cm), 6 with the written path (6 within 5 cm) and 8 with
# the log swing term as well (6 within 5 cm, the feet skating 0.96x the input's, median, against 1.84x)
FEET_PAUSED_EDITS = {**FEET_DEFAULTS, "feet_floor": "kept"}
FEET_OTHER_EDITS = {**FEET_DEFAULTS, "feet_floor": "kept", "feet_path": "written", "feet_swing": "log"}


def adds_steps(base, target) -> bool:
    """Whether the pattern ``target (F, 2)`` only adds steps to the labels ``base (F, 2)``: it differs from them,
    and every frame it changes is a stance frame made a swing, inside a stance of the same leg that keeps a
    stance frame on each side (a new swing, not a swing made longer, moved or removed)."""
    from .patterns import runs

    base, target = np.asarray(base) > 0.5, np.asarray(target) > 0.5
    changed = base != target
    if not changed.any() or (target & ~base).any():
        return False
    for leg in range(base.shape[1]):
        for v, a, b in runs(changed[:, leg].astype(np.float32)):
            if v and (a == 0 or b == len(base) or not (base[a - 1, leg] and base[b, leg]
                                                        and target[a - 1, leg] and target[b, leg])):
                return False
    return True


def check_stance(stance: str, name: str = "stance") -> str:
    """``stance`` if it is one of :data:`FEET_STANCE_LOSSES`, else a ValueError naming them (and ``name``, the
    caller's argument); :func:`check_swing`, :func:`check_floor`, :func:`check_frames` and :func:`check_path` alike
    for :data:`FEET_SWING_LOSSES`, :data:`FEET_FLOORS`, :data:`FEET_FRAMES_CHOICES` and :data:`FEET_PATHS`."""
    return check_choice(name, stance, FEET_STANCE_LOSSES)


def check_swing(swing: str, name: str = "swing") -> str:
    return check_choice(name, swing, FEET_SWING_LOSSES)


def check_floor(floor: str, name: str = "floor") -> str:
    return check_choice(name, floor, FEET_FLOORS)


def check_frames(frames: str, name: str = "frames") -> str:
    return check_choice(name, frames, FEET_FRAMES_CHOICES)


def check_path(path: str, name: str = "path") -> str:
    return check_choice(name, path, FEET_PATHS)


@partial(jax.jit, static_argnames=("rules",))
def path_reference(manifold: ManifoldModel, features, hip, rules=None):
    """``(F, 2)``: the ground path (x, z, cm) of the root of ``features`` animated along ``hip`` (the input's
    own animation, in the frame :func:`~jaxcontact.manifold.model.animate` places it; the root is joint 0), which the feet
    objective's ``path="written"`` term keeps the edited animation's root on."""
    pos = animate(manifold, jnp.asarray(features), jnp.asarray(hip), rules=rules)
    return pos[:, 0][:, jnp.array([0, 2])]


def stance_miss(c, stance: str = FEET_STANCE_LOSS):
    """The feet objective's term on a stance frame of soft contact label ``c`` ∈ (0, 1]: ``-log c`` (``"log"``) or
    ``(1 − c)²`` (``"squared"``). The log's argument is clipped at 1e-6, below which it has no slope (a foot both
    well above the floor and moving fast on a stance frame); the validation and test figures are of this form."""
    return -jnp.log(jnp.clip(c, 1e-6, 1.0)) if stance == "log" else (1.0 - c) ** 2


@partial(jax.jit, static_argnames=("rules",))
def rest_heights(manifold: ManifoldModel, features, hip, rules=None):
    """``(4,)`` each foot joint's rest height (cm): its soft minimum over the frames of the animation ``features``
    and ``hip`` decode to, the height the hard rule measures from."""
    pos = animate(manifold, jnp.asarray(features), jnp.asarray(hip), rules=manifold.rules if rules is None else rules)
    return foot_rest_heights(pos, manifold.feet())


def swing_miss(low_logits, swing: str = FEET_SWING_LOSS):
    """The feet objective's term on a swing frame, from the leg's two joints' "low" logits ``(..., 2)`` (ankle, toe;
    :func:`soft_foot_tests` before its logistic): ``"squared"``, (ankle or toe low)², or ``"log"``, −log(neither
    low) = softplus(ankle's) + softplus(toe's), computed from the logits so that a joint far below the margin
    gives a finite value and a slope of 1 a logit unit."""
    if swing == "log":
        return jnp.sum(jax.nn.softplus(low_logits), axis=-1)
    low = jax.nn.sigmoid(low_logits)
    return (1 - (1 - low[..., 0]) * (1 - low[..., 1])) ** 2


def _feet_loss(params, args, stance: str = FEET_STANCE_LOSS, path: str = FEET_PATH, swing: str = FEET_SWING_LOSS):
    """Σ miss + λ‖path − path_ref‖² + μ Σ slide + σ‖δ‖² + ρ‖Δz‖², ĥ = ĥ₀ + G δ · std, ``miss`` per frame and leg: where
    the pattern says stance −log c̃ (``stance="log"``) or (1 − c̃)² (``"squared"``), where it says swing
    :func:`swing_miss` (``swing``); the path the integrated hip against h's (``path="hip"``) or the decoded root's
    ground path against ``p_ref`` (``"written"``); slide the feet's Fv-weighted steps over every frame."""
    delta, dz = params
    manifold, mus, h, h0, target, weight, lam, sigma, rho, mu, basis, std, feet, rules, p_ref, rest, kappa = args
    h_hat = h0 + (basis @ delta) * std
    pos = animate(manifold, decode_latents(manifold, mus + dz, h_hat), h_hat, rules=rules)
    slow_l, low_l = _soft_logits(pos, feet, EPS_V, EPS_H, SOFT_WIDTH_V, SOFT_WIDTH_H, rest)
    slow, low = jax.nn.sigmoid(slow_l), jax.nn.sigmoid(low_l)
    # stance frames: in contact by Eq. 2 (slow and low); swing frames: lifted (neither joint low), so that a
    # foot sliding fast along the floor, which Eq. 2 also reads as off the ground, does not count as a step
    legs_low = jnp.stack([low_l[..., 0:2], low_l[..., 2:4]], axis=-2)  # (F, 2 legs, 2 joints)
    miss = jnp.where(target > 0.5, stance_miss(_legs_or(slow * low), stance), kappa * swing_miss(legs_low, swing))
    if path == "written":
        off = pos[:, 0][:, jnp.array([0, 2])] - p_ref
    else:
        off = integrate_hip(h_hat)[0][:, [0, 2]] - integrate_hip(h)[0][:, [0, 2]]
    fp = pos[:, jnp.asarray(feet)]
    slide = foot_slide(fp, fp[..., 1]) * (fp.shape[0] - 1) * fp.shape[1]  # the sum over frame steps and joints
    # with a fixed rest height, a foot below it is pushed back up (cm²): lowering one foot through the floor would
    # otherwise meet a stance, and, measured from the clip's own minimum, lift every other frame off it
    # and on the pattern's stance frames the leg's lower joint is held at its rest height (cm²), so that the whole
    # body rising leaves no stance frame "low" by the 5 cm margin alone
    if rest is None:
        sink = 0.0
    else:
        above = fp[..., 1] - rest  # (F, 4)
        lowest = jnp.minimum(above[:, 0::2], above[:, 1::2])  # per leg (left, right): its ankle or toe, (F, 2)
        sink = (jnp.sum(jnp.clip(-above, 0.0, None) ** 2)
                + FEET_PLANT_WEIGHT * jnp.sum(weight * (target > 0.5) * jnp.clip(lowest, 0.0, None) ** 2))
    return (jnp.sum(weight * miss) + lam * jnp.sum(off**2) + mu * slide + sink
            + sigma * jnp.sum(delta**2) + rho * jnp.sum(dz**2))


class FeetState(NamedTuple):
    """Where a feet solve stands: the hip change ``delta (K, 3)`` (knots, in f_δ's hip std), the latent
    change ``dz (n, *latent)``, Adam's state and the steps taken."""

    delta: jax.Array
    dz: jax.Array
    opt_state: tuple
    steps: jax.Array


@partial(jax.jit, static_argnames=("smoothing", "learning_rate"))
def feet_init(manifold: ManifoldModel, features, hip, smoothing: float = 3.0, learning_rate: float = FEET_LEARNING_RATE):
    """``(latents, FeetState)`` to start a feet solve of a clip: its windows' posterior means and zero
    changes."""
    h = jnp.asarray(hip)
    mus = window_latents(manifold, features, h)
    delta = jnp.zeros((len(knots(h.shape[0], smoothing)), 3), h.dtype)
    dz = jnp.zeros_like(mus)
    return mus, FeetState(delta, dz, optax.adam(learning_rate).init((delta, dz)), jnp.zeros((), jnp.int32))


@partial(jax.jit, static_argnames=("steps", "smoothing", "rules", "learning_rate", "stance", "path", "swing"))
def feet_steps(manifold: ManifoldModel, fdelta: ContactModel, mus, hip, target, h_start, state: FeetState, lam=1e-3,
               sigma=1.0, rho=FEET_LATENT_WEIGHT, weight=None, p_ref=None, mu=FEET_SKATING_WEIGHT, rest=None,
               swing_weight=FEET_SWING_WEIGHT, *,
               steps: int = 20,
               smoothing: float = 3.0, rules=None, learning_rate: float = FEET_LEARNING_RATE, stance: str = FEET_STANCE_LOSS,
               path: str = FEET_PATH, swing: str = FEET_SWING_LOSS):
    """``steps`` Adam steps of the feet objective from ``state``: the hip ĥ = ``h_start`` + G δ · std and
    the latents ``mus`` + Δz are moved so that the soft contact labels of the animation they decode to give
    ``target (F, 2)`` where ``weight (F, 2)`` (default 1 everywhere; :func:`edit_weight` for the frames an edit
    changes) is non-zero, the feet's slide weighted by ``mu``, the path kept near ``hip``'s integrated path
    (``path="hip"``; ``p_ref`` is not read) or the decoded root's ground path near ``p_ref (F, 2)`` (``"written"``:
    :func:`path_reference` of the input); ``stance`` the stance frames' term (:data:`FEET_STANCE_LOSSES`), ``swing``
    the swing frames' (:data:`FEET_SWING_LOSSES`, :func:`swing_miss`), weighted ``swing_weight`` (a number or
    ``(F, 2)``); ``rest
    (4,)`` (:func:`rest_heights`, default None: each joint's soft minimum over the decoded frames, as the hard rule)
    the foot joints' fixed rest heights the height test measures from, a foot below them penalised by its depth
    squared (cm²). Returns ``(state, loss)``;
    compiled once per clip length and step count (the weights are arguments)."""
    check_stance(stance)
    check_swing(swing)
    check_path(path)
    if path == "written" and p_ref is None:
        raise ValueError("path 'written' needs p_ref, the input's root path (path_reference)")
    h = jnp.asarray(hip)
    basis = jnp.asarray(change_basis(h.shape[0], smoothing))
    target = jnp.asarray(target, h.dtype)
    weight = jnp.ones_like(target) if weight is None else jnp.asarray(weight, h.dtype)
    args = (manifold, mus, h, jnp.asarray(h_start), target, weight, lam, sigma, rho, mu, basis,
            jnp.asarray(fdelta.hip_std), manifold.feet(), manifold.rules if rules is None else rules,
            None if p_ref is None else jnp.asarray(p_ref, h.dtype), None if rest is None else jnp.asarray(rest, h.dtype),
            jnp.asarray(swing_weight, h.dtype))
    opt = optax.adam(learning_rate)

    def body(_, carry):
        params, opt_state = carry
        g = jax.grad(_feet_loss)(params, args, stance, path, swing)
        upd, opt_state = opt.update(g, opt_state, params)
        return optax.apply_updates(params, upd), opt_state

    (delta, dz), opt_state = jax.lax.fori_loop(0, steps, body, ((state.delta, state.dz), state.opt_state))
    return FeetState(delta, dz, opt_state, state.steps + steps), _feet_loss((delta, dz), args, stance, path, swing)


def edit_weight(frames: int, event_frames, radius: int = 15) -> np.ndarray:
    """``(F, 2)`` weights of the feet objective: 1 on both legs within ``radius`` frames of any requested
    event (``event_frames``), 0 elsewhere, so that the solve changes the motion where the edit asks and
    nowhere else (asked of every frame, the lifted-swing term raised every step of a walk)."""
    w = np.zeros((frames, 2), np.float32)
    for f in event_frames:
        w[max(0, f - radius) : f + radius + 1] = 1.0
    return w


@partial(jax.jit, static_argnames=("smoothing",))
def feet_result(manifold: ManifoldModel, fdelta: ContactModel, mus, h_start, state: FeetState, smoothing: float = 3.0):
    """The solved hip ĥ ``(F, 3)`` and its decoded features ``(F, 12·J)`` of a feet solve's state."""
    h0 = jnp.asarray(h_start)
    h_hat = h0 + (jnp.asarray(change_basis(h0.shape[0], smoothing)) @ state.delta) * jnp.asarray(fdelta.hip_std)
    return h_hat, decode_latents(manifold, mus + state.dz, h_hat)

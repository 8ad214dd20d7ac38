"""The file-to-file jobs as library functions over :class:`~jaxcontact.Motion`\\ s.

Each function takes motions as :func:`jaxcontact.load_bvh` gives them (or paths to BVH files), on the
caller's own skeleton, frame rate and units, and returns motions on the same skeleton (its static root,
its joints the model lacks below the model's joints, its channels), at the model's 30 fps. Windows,
cross-fades, resampling and putting the output back on the input's skeleton happen inside:

* :func:`transfer_motion`: style transfer with the three dials;
* :func:`project_motion`: the motion through the manifold, optionally along a faster or slower hip or
  another motion's hip;
* :func:`sample_motion`: new motions that follow a motion's hip;
* :func:`edit_motion`: a new contact pattern without a reference motion (the paper's Eq. 6), returning the
  edited motion and an :class:`EditResult` that judges every requested contact event on the labels of the
  animation it returns.

The command line, the demo and the experiments call these. How a model runs (its dials and
reconstruction) comes from :class:`~jaxcontact.core.rules.InferenceRules`: the model's own, as its
file carries them (:func:`model_rules`), unless ``rules`` is given; ``InferenceRules.paper()`` gives the
paper's. Nothing here prints; :func:`edit_motion` reports its stages through ``progress(stage, done, total)``.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np

from .core.checks import check_choice, check_count, check_number, json_safe
from .core.motion import Motion
from .core.rules import InferenceRules

__all__ = ["InferenceRules", "DialWeights", "model_rules", "with_rules", "model_clip", "onto_model", "OnModel", "transfer_motion", "TransferReport",
           "project_motion", "ProjectReport", "sample_motion", "edit_motion", "EditResult", "EventCheck", "judge_events",
           "requested_events", "EVENT_TOLERANCE", "OBJECTIVES"]

EVENT_TOLERANCE = 3  # frames at 30 fps (0.1 s) within which a requested contact event counts as realised
FEET_CHECK_EVERY = 40  # with feet_stop, the feet solve's steps between two judgements of the written animation
FEET_STOP_SKATING = 1.3  # ... and the most its feet may skate (Fv) against the input's for the solve to stop there
# how far (cm) a foot joint's rest height (the soft minimum of its height over the clip) may fall below the input's
# for the edit to hold: more, and a viewer sees that foot go through the floor. Within one real take it moves less:
# between the first and the second half of a walk, the largest of the four foot joints' differences is 0.30 cm median
# and 0.76 cm at most over the 141 training walks, 0.27 and 0.69 cm over the 19 validation walks
# (experiments/floor_spread.py)
FLOOR_SINK_CM = 1.0
OBJECTIVES = ("fdelta", "feet")  # what a contact edit asks for the pattern: f_δ of the hip (Eq. 6), the written feet


class DialWeights(NamedTuple):
    """The three dials of a transfer: 0 keeps the content's, 1 takes the other motion's."""

    style: float = 1.0
    contact: float = 0.0
    trajectory: float = 0.0


# ------------------------------------------------------------------------------ models and their rules


@functools.lru_cache(maxsize=4)
def _bundled(kind: str):
    """The bundled model of a kind, loaded once per process."""
    if kind == "transfer":
        from .transfer import load
    elif kind == "manifold":
        from .manifold import load
    elif kind == "fdelta":
        from .fdelta import load
    else:  # pragma: no cover - internal
        raise ValueError(kind)
    return load()


def model_rules(model) -> InferenceRules:
    """The rules a loaded model (a manifold or a style-transfer model) runs by, as its file carries them."""
    return model.rules


def with_rules(model, rules: InferenceRules):
    """``model`` (a manifold or a style-transfer model) running by ``rules``."""
    if not isinstance(rules, InferenceRules):
        raise TypeError(f"rules must be an InferenceRules, got {type(rules).__name__}")
    return model.with_rules(rules)


def _resolve(model, kind: str, rules: InferenceRules | None):
    model = _bundled(kind) if model is None else model
    rules = model_rules(model) if rules is None else rules
    return with_rules(model, rules), rules


# ------------------------------------------------------------------------------ motions onto the model


def _as_motion(motion, role: str, source: str | None = None) -> tuple[Motion, str]:
    """A :class:`Motion` and the name errors call it by (``source``, else its path, else its role); a path
    is loaded."""
    if isinstance(motion, Motion):
        return motion, source or f"the {role} motion"
    if isinstance(motion, (str, Path)):
        from .io.bvh import load_bvh

        return load_bvh(motion), f"{motion} ({role})"
    raise TypeError(f"the {role} motion must be a Motion or a path to a BVH file, got {type(motion).__name__}")


def model_clip(motion: Motion, manifold, source: str = "motion", min_frames: int | None = None, profile=None):
    """A motion as a :class:`~jaxcontact.Clip` on ``manifold``'s skeleton profile. A motion on another
    skeleton is an error naming ``source``, both skeletons and the joints that differ (:func:`onto_model`
    retargets such a motion instead); with ``min_frames``, so is a shorter clip (at 30 fps). Joints the model
    lacks that hang below its joints with only such joints under them (fingers, props) are left out of the
    clip (the ``*_motion`` functions write them back from the input with
    :func:`~jaxcontact.representation.prepare.onto_skeleton`); one between the model's joints is an error."""
    from .core.profiles import get_profile
    from .representation.clip import encode_motion

    profile = get_profile(manifold.profile) if profile is None else profile
    if profile.missing(motion.skeleton):
        encode_motion(motion, profile, source=source)  # raises, naming the joints the skeleton lacks
    want = tuple(manifold.skeleton.names)
    differs = _model_difference(motion.skeleton, profile.root, want)
    if differs is not None:
        have, what = differs
        raise ValueError(f"{source}: its skeleton ({profile.name}, {have} joints) is not the "
                         f"model's ({manifold.profile}, {len(want)} joints): {what}")
    below = [motion.skeleton.names[j] for j in _below(motion.skeleton, motion.skeleton.index(profile.root))]
    # joints the model lacks, each with only such joints below it (fingers, props): left out of the clip here,
    # and written back from the input by onto_skeleton
    clip = encode_motion(motion, profile, joints=want if tuple(below) != want else None, source=source)
    if min_frames is not None and clip.num_frames < min_frames:
        raise ValueError(f"{source}: {clip.num_frames} frames at 30 fps, fewer than the model's "
                         f"{min_frames}-frame window ({min_frames / 30:.2f} s)")
    return clip


def _below(skeleton, root: int) -> list[int]:
    """``root`` and the joints below it, in the skeleton's order (what the representation keeps)."""
    out = {root}
    for j, p in enumerate(skeleton.parents):
        if p in out:
            out.add(j)
    return sorted(out)


def _model_difference(skeleton, root: str, want: tuple) -> tuple[int, str] | None:
    """None when the joints at and below ``root`` are the model's joints ``want`` in its order, with only
    whole subtrees of other joints below them (fingers, props); else the number of those joints and what
    differs, in words."""
    keep = _below(skeleton, skeleton.index(root))
    have = [skeleton.names[j] for j in keep]
    extra = [n for n in have if n not in want]
    lacking = [n for n in want if n not in have]
    between = []  # joints the model lacks with a model joint below them
    for j in keep[1:]:
        if skeleton.names[j] in want:
            p = skeleton.parents[j]
            while p != keep[0]:
                if skeleton.names[p] not in want and skeleton.names[p] not in between:
                    between.append(skeleton.names[p])
                p = skeleton.parents[p]
    in_order = tuple(n for n in have if n in want) == want
    if not lacking and not between and in_order:
        return None
    what = "; ".join(x for x in (f"joints not in the model: {extra}" if extra else "",
                                 f"model joints missing: {lacking}" if lacking else "",
                                 f"{between} lie between the model's joints, so they cannot be left out"
                                 if between else "",
                                 "the model's joints come in another order" if not lacking and not in_order
                                 else "") if x)
    return len(have), what


class OnModel(NamedTuple):
    """A motion on the model's skeleton (:func:`onto_model`): ``clip`` for the model, ``back`` to put a
    motion decoded on the model's skeleton onto the input's own rig (its joints, offsets, channels, units
    and frame rate), ``match`` how the input's joints were read, ``retargeted`` whether the input's skeleton
    is another than the model's."""

    clip: object
    back: Callable[[Motion], Motion]
    match: object
    retargeted: bool


def onto_model(motion: Motion, manifold, source: str = "motion", min_frames: int | None = None, *,
               skeleton_map: dict | None = None, units=None) -> OnModel:
    """``motion`` onto ``manifold``'s skeleton. A file of the model's own skeleton family whose joints are the
    model's (joints below them allowed) is encoded as it is; any other skeleton whose joints
    :func:`~jaxcontact.core.skeleton_map.match_skeleton` can map (with ``skeleton_map``, canonical joint → the
    file's joint, and ``units``, a unit name or centimetres per file unit, overriding) is retargeted onto the
    model's skeleton (:mod:`jaxcontact.representation.retarget`) and back."""
    from .core.skeleton_map import match_skeleton
    from .representation.prepare import onto_skeleton
    from .representation.retarget import retarget

    kw = {"units": units} if isinstance(units, str) or units is None else {"scale": check_number("units", units, 0.0, above=True)}
    match = match_skeleton(motion.skeleton, mapping=skeleton_map, source=source, **kw)
    profile = match.profile()
    if (match.family == manifold.profile and not skeleton_map and not profile.missing(motion.skeleton)
            and _model_difference(motion.skeleton, profile.root, tuple(manifold.skeleton.names)) is None):
        clip = model_clip(motion, manifold, source, min_frames, profile=profile)
        return OnModel(clip, lambda decoded: onto_skeleton(motion, decoded), match, False)
    rt = retarget(motion, manifold.skeleton, _model_match(manifold), match, source)
    clip = model_clip(rt.onto, manifold, source, min_frames)
    return OnModel(clip, rt.back, match, True)


def _model_match(manifold):
    from .core.skeleton_map import match_skeleton

    return match_skeleton(manifold.skeleton, source="the model's skeleton")


def _written(manifold, on: OnModel, features, hip, rules: InferenceRules) -> Motion:
    """Decoded features along ``hip`` from the clip's start, on the input's own rig."""
    from .manifold import decoded_motion

    return on.back(decoded_motion(manifold, on.clip, features, hip, rules))


# ------------------------------------------------------------------------------ the jobs


def _check_weights(weights) -> DialWeights:
    if isinstance(weights, dict):
        unknown = set(weights) - set(DialWeights._fields)
        if unknown:
            raise ValueError(f"weights: unknown dial(s) {sorted(unknown)}; the dials are {DialWeights._fields}")
        weights = DialWeights(**weights)
    elif not isinstance(weights, DialWeights):
        weights = DialWeights(*weights)
    return DialWeights(*(check_number(f"the {name} weight", w, 0.0, maximum=1.0) for name, w in zip(DialWeights._fields, weights)))


REALISE_FEET_STEPS = 200  # the whole feet solve of realise_contacts, as its numbers were measured
REALISE_FEET_STEPS_PAUSED = 400  # ... where the contact motion's footfalls pause the walk (both feet down for a swing)
REALISE_FEET_STANCE = "squared"  # ... and its stance term
REALISE_FEET_PATH = "hip"  # ... and its path term
# ... and what its height test measures from (control.feet.FEET_FLOORS): "kept", the rest heights of the output as
# the dial writes it, fixed (since 2026-12-25; before, "own", with which the solve pushed a foot 1.4-3.1 cm through
# the floor on each of the 6 validation pairs). Chosen on those pairs (experiments/results/control/contact-dial-val/):
# P/R against the contact motion 0.973 / 0.977 against 0.790 / 0.862, SA 1.00 against 0.83, Fv 1.52x the content's
# against 0.34x
REALISE_FEET_FLOOR = "kept"
# (experiments/results/control/contact-dial-*; the edits' own default, FEET_STEPS, is 400 since)


class TransferReport(NamedTuple):
    """What a whole-clip transfer decided window by window, beside its motion.

    ``windows``: the content's windows ``[(start, stop)]`` in seconds (30 fps frames of the model's clip);
    ``no_gait``: for each dial of the rules that needs a steady gait in both hips (``"style"``, the ``"gait"``
    style dial; ``"contact"``, the ``"timing"`` contact dial; each only at a weight above 0), the windows where it
    found none (f_δ's contacts of a hip, or for the contact dial of the content's own hip too, do not alternate,
    or cover less than a cycle, or, for the style dial, the two cadences differ by more than
    ``STYLE_GAIT_MAX_CADENCE_RATIO``): there the style dial left the hip's gait as it is, and the contact dial
    blended the two gaits out of step (its ``"gait"`` rule); ``"limbs"``, the ``"walking"`` style-limbs rule, the
    windows where the content does not walk, whose arms and legs kept the content's. Dials that need no gait are
    absent."""

    windows: tuple
    no_gait: dict

    def message(self) -> str | None:
        """One line per dial that found no gait somewhere, or None."""
        what = {"style": "the gait style dial left the hip's gait as it is there",
                "contact": "the timing contact dial blended the two gaits out of step there (its gait rule)",
                "limbs": "the arms and legs kept the content's there, the spine its motion in the styled posture"}
        lack = {"limbs": "no walk"}  # the limbs rule asks for a walk, the dials for a steady gait
        lines = []
        for dial, spans in self.no_gait.items():
            if spans:
                merged = []
                for a, b in spans:
                    if merged and a <= merged[-1][1]:
                        merged[-1][1] = max(merged[-1][1], b)
                    else:
                        merged.append([a, b])
                at = ", ".join(f"{a:.1f}-{b:.1f} s" for a, b in merged)
                lines.append(f"{lack.get(dial, 'no steady gait')} in {len(spans)} of {len(self.windows)} windows ({at}): "
                             f"{what[dial]}")
        return "\n".join(lines) or None

    def to_dict(self) -> dict:
        return {"windows": len(self.windows), "no_gait": {k: [list(v) for v in spans] for k, spans in self.no_gait.items()}}


def transfer_motion(content, style, *, contact=None, trajectory=None, weights=DialWeights(), rules=None, model=None,
                    lock_feet: bool = False, realise_contacts: bool = False, skeleton_map: dict | None = None,
                    units=None, progress: Callable[[str, int, int], None] | None = None, report: bool = False):
    """Style transfer of whole motions: ``content`` restyled by ``style``, with the contact timing of
    ``contact`` and the path of ``trajectory`` dialled in (each default: the style motion).

    Args:
        content, style, contact, trajectory: :class:`Motion`\\ s or BVH paths, each on any skeleton whose
            joints :func:`~jaxcontact.core.skeleton_map.match_skeleton` maps (each may be another; those
            that are not the model's are retargeted onto it), each at least one window long; the others are
            cut into windows paired with the content's and cycled when shorter.
        weights: :class:`DialWeights` (or a dict or a triple): style, contact, trajectory in [0, 1].
        rules: :class:`InferenceRules` (default: the model's own).
        model: a :class:`~jaxcontact.transfer.TransferModel` (default: the bundled one).
        lock_feet: lock the output's feet by IK on f_δ of its hip (a post-process, not the paper's method).
        realise_contacts: at contact weight 1, solve the written animation's feet for the contact motion's own
            footfalls (its contact labels, frame by frame: window k of the content is paired with window k of
            the contact motion, which must be at least as long), as :func:`edit_motion`'s ``"feet"`` objective
            does (a departure: the decoded legs follow the latent more than the hip, so the contact motion's
            timing otherwise reaches the written feet in part). Not with ``lock_feet``.
        progress: with ``realise_contacts``, the solve's ``progress(stage, done, total)``.
        skeleton_map, units: for the content's skeleton (see :func:`onto_model`); the other motions are read
            as their joint names say.
        report: also return a :class:`TransferReport` (the windows where a dial that needs a gait found none:
            a kick, a bow, a pose held).

    Returns:
        The transferred motion on the content's skeleton, in its units, world frame and frame rate (30 fps
        for the model's own skeleton family); with ``report``, ``(motion, TransferReport)``.
    """
    from .transfer.api import lock_output_feet, transfer_clip

    weights = _check_weights(weights)
    if lock_feet and realise_contacts:
        raise ValueError("lock_feet and realise_contacts both set the feet: choose one")
    if realise_contacts and weights.contact != 1.0:
        raise ValueError(f"realise_contacts asks the written feet for the contact motion's own footfalls: it needs "
                         f"contact weight 1, got {weights.contact:g}")
    model, rules = _resolve(model, "transfer", rules)
    m = model.manifold
    motions = {"content": content, "style": style, "contact": contact, "trajectory": trajectory}
    clips, on_content = {}, None
    for role, x in motions.items():
        if x is None:
            clips[role] = None
            continue
        motion, source = _as_motion(x, role)
        kw = {"skeleton_map": skeleton_map, "units": units} if role == "content" else {}
        on = onto_model(motion, m, source, min_frames=m.window, **kw)
        clips[role] = on.clip
        if role == "content":
            on_content = on
    if realise_contacts:
        timing = clips["contact"] if clips["contact"] is not None else clips["style"]
        if timing.num_frames < clips["content"].num_frames:
            raise ValueError(f"realise_contacts: the contact motion has {timing.num_frames} frames at 30 fps, the "
                             f"content {clips['content'].num_frames}; its footfalls are asked for frame by frame, so "
                             "it must be at least as long")
    pair = lambda c: None if c is None else (c.features, c.hip)  # noqa: E731
    feats, hip, gaits = transfer_clip(model, *(pair(clips[r]) for r in motions), style_weight=weights.style,
                                      contact_weight=weights.contact, trajectory_weight=weights.trajectory, with_gaits=True)
    from .core.batching import window_starts
    from .representation.prepare import FPS

    # a dial at 0 changes nothing anyway
    acting = {"style": weights.style > 0, "contact": weights.contact > 0, "limbs": weights.style > 0}
    starts = window_starts(clips["content"].num_frames, model.window)  # the content's windows, as transfer_clip's
    summary = TransferReport(tuple((s / FPS, (s + model.window) / FPS) for s in starts),
                             {dial: tuple((a / FPS, b / FPS) for a, b, ok in w if not ok) for dial, w in gaits.items()
                              if acting[dial]})
    from .manifold import decoded_motion

    out = decoded_motion(m, clips["content"], feats, hip, rules)
    if lock_feet:  # on the output's own f_δ(H), the contacts its hip asks for
        out = lock_output_feet(model, clips["content"], out, hip)
    if realise_contacts:  # the written feet solved for the contact motion's own footfalls (the whole solve, as
        # its numbers were measured: experiments/results/control/contact-dial-*)
        target = np.asarray(timing.contacts[: clips["content"].num_frames], np.float32)
        # the step counts edit_motion chose by itself when these numbers were measured: more where the walk pauses
        edited, _ = edit_motion(on_content.back(out), target, objective="feet", model=m, fdelta=model.fdelta,
                                rules=InferenceRules(**rules.reconstruction()), baselines=False, feet_stop=False,
                                feet_steps=(REALISE_FEET_STEPS, REALISE_FEET_STEPS_PAUSED),
                                feet_stance=REALISE_FEET_STANCE, feet_settings="default",
                                feet_path=REALISE_FEET_PATH, feet_floor=REALISE_FEET_FLOOR, progress=progress)
        return (edited, summary) if report else edited
    out = on_content.back(out)
    return (out, summary) if report else out


class ProjectReport(NamedTuple):
    """What :func:`project_motion` asked of a walk's stance and what its written animation has: the new hip's
    mean ground speed (cm/s, the model's skeleton), the stance share asked (None: the manifold's own), each
    leg's written share (the labels of the returned animation, on its rig), the feet solve's steps (0: no
    solve), and whether the speed lies outside the walks the stance-share relation was fitted on."""

    speed_cm_s: float
    stance_asked: float | None
    stance_written: tuple[float, float]
    feet_steps: int
    beyond_fit: bool

    def to_dict(self) -> dict:
        return json_safe({**self._asdict(), "stance_written": list(self.stance_written)})


def project_motion(motion, *, speed=None, hip_from=None, stance=None, rules=None, model=None, fdelta=None,
                   report: bool = False, progress: Callable[[str, int, int], None] | None = None,
                   skeleton_map: dict | None = None, units=None):
    """A motion through the manifold: each window encoded and decoded, D(E(x).μ, h), along its own hip, or,
    with ``speed`` (the hip's ground speed × ``speed``, turns kept) or ``hip_from`` (another motion's hip,
    its first frames), its own latents decoded along the new hip.

    Args:
        motion: a :class:`Motion` or BVH path on any skeleton :func:`onto_model` reads (``skeleton_map`` and
            ``units`` for it); the result is on its rig, at its frame rate.
        speed: a factor > 0 (None or 1: the motion's own speed).
        hip_from: a :class:`Motion` or BVH path (any skeleton) at least as long (at 30 fps) as ``motion``.
        stance: None (the paper's: the manifold decodes the legs along the new hip), ``"fit"`` (a departure:
            each leg asked for the stance share real walks have at the new hip's speed,
            :func:`jaxcontact.control.speed.stance_fit`) or a share in (0, 1). The motion's own contact pattern,
            each stance resized about its middle to that share (:func:`jaxcontact.control.stance_share`), is
            asked of the decoded animation's own feet over the hip and the latents (the feet objective of
            :mod:`jaxcontact.control.feet`, every frame, the new hip's path kept, the feet's heights measured
            from their rest heights before the solve and kept from sinking below them), judged every
            :data:`~jaxcontact.control.speed.STANCE_CHECK_EVERY` steps on the written labels; the result is the
            judgement nearest the share (stopping once both legs are within
            :data:`~jaxcontact.control.speed.STANCE_STOP`, at most :data:`~jaxcontact.control.speed.STANCE_STEPS`).
        rules: :class:`InferenceRules` (default: the manifold's own); they decide the reconstruction.
        model: a :class:`~jaxcontact.manifold.ManifoldModel` (default: the bundled one).
        fdelta: f_δ, whose hip scale the feet solve's hip changes are in (default: the bundled one); read only
            with ``stance``.
        report: also return a :class:`ProjectReport`.
        progress: called as ``progress(stage, done, total)`` during the feet solve.

    Returns:
        the motion, or ``(motion, ProjectReport)`` with ``report``.
    """
    from .control import decode_along_jit, replace_hip, scale_speed
    from .manifold import project_clip
    from .representation.clip import encode_motion
    from .representation.features import integrate_hip

    if speed is not None:
        speed = check_number("speed", speed, 0.0, above=True)
    if stance is not None and stance != "fit":
        if isinstance(stance, str):
            raise ValueError(f"stance must be None, 'fit' or a share between 0 and 1, got {stance!r}")
        stance = check_number("stance", stance, 0.0, above=True)
        if stance >= 1:
            raise ValueError(f"stance must be a share between 0 and 1, got {stance!r}")
    model, rules = _resolve(model, "manifold", rules)
    original, source = _as_motion(motion, "input")
    on = onto_model(original, model, source, min_frames=model.window if stance is not None else None,
                    skeleton_map=skeleton_map, units=units)
    clip = on.clip
    hip = clip.hip
    if hip_from is not None:
        other, other_source = _as_motion(hip_from, "hip")
        hip = np.asarray(replace_hip(hip, onto_model(other, model, other_source).clip.hip))
    if speed is not None and speed != 1:
        hip = np.asarray(scale_speed(hip, speed))
    if hip_from is not None or (speed is not None and speed != 1):  # the clip's own latents along the new hip
        feats = np.asarray(decode_along_jit(model, clip.features, clip.hip, hip))
    else:
        feats = project_clip(model, clip.features, clip.hip)
    out = _written(model, on, feats, hip, rules)
    profile = on.match.profile()  # the input's own rig: the written stance is judged there

    def shares(m: Motion) -> tuple[float, float]:
        c = encode_motion(m, profile, source=source).contacts
        return float(c[:, 0].mean()), float(c[:, 1].mean())

    if stance is None and not report:
        return out
    from .control import speed as sp

    v = sp.ground_speed(np.asarray(integrate_hip(hip)[0]))
    fit = sp.stance_fit()
    asked, steps = None, 0
    if stance is not None:
        from .control import feet as ft
        from .control import stance_share
        from .representation import contacts as ct

        if stance == "fit" and (fit.eps_v, fit.eps_h) != (ct.EPS_V, ct.EPS_H):
            raise ValueError(f"the stance-share fit was labelled at eps_v {fit.eps_v}, eps_h {fit.eps_h}; the labels "
                             f"here use {ct.EPS_V}, {ct.EPS_H}")
        asked = fit.share_at(v) if stance == "fit" else float(stance)
        if not 0.0 < asked < 1.0:
            raise ValueError(f"the stance share the fit gives at {v:.0f} cm/s is {asked:.3f}, outside (0, 1); the fit "
                             f"covers {fit.speed_range[0]:.0f}-{fit.speed_range[1]:.0f} cm/s")
        target = stance_share(clip.contacts, asked)
        f = _bundled("fdelta") if fdelta is None else fdelta
        say = progress or (lambda stage, done, total: None)
        mus, state = ft.feet_init(model, clip.features, clip.hip)
        rest = ft.rest_heights(model, feats, hip, rules)  # the feet's rest heights as decoded, which the solve keeps
        best = (max(abs(x - asked) for x in shares(out)), 0, out)
        while best[0] > sp.STANCE_STOP and int(state.steps) < sp.STANCE_STEPS:
            say("stance solve", int(state.steps), sp.STANCE_STEPS)
            state, _ = ft.feet_steps(model, f, mus, hip, target, hip, state, ft.FEET_PATH_WEIGHT, 1.0,
                                     rest=rest, steps=sp.STANCE_CHECK_EVERY, rules=rules)
            hh, ff = ft.feet_result(model, f, mus, hip, state)
            m = _written(model, on, np.asarray(ff), np.asarray(hh), rules)
            err = max(abs(x - asked) for x in shares(m))
            if err < best[0]:
                best = (err, int(state.steps), m)
        say("stance solve", sp.STANCE_STEPS, sp.STANCE_STEPS)
        _, steps, out = best
    if not report:
        return out
    return out, ProjectReport(v, asked, shares(out), steps, not fit.covers(v))


def sample_motion(hip_from, n: int = 1, *, seed: int = 0, rules=None, model=None, skeleton_map: dict | None = None,
                  units=None) -> list[Motion]:
    """``n`` motions drawn from the manifold's prior that follow the hip of ``hip_from`` (a :class:`Motion`
    or BVH path on any skeleton :func:`onto_model` reads), each on its rig, from its start (seed ``seed``)."""
    import jax

    from .manifold import sample_clip

    check_count("n", n)
    model, rules = _resolve(model, "manifold", rules)
    original, source = _as_motion(hip_from, "hip")
    on = onto_model(original, model, source, skeleton_map=skeleton_map, units=units)
    samples = sample_clip(model, on.clip.hip, int(n), jax.random.PRNGKey(seed))
    return [_written(model, on, samples[k], None, rules) for k in range(int(n))]


# ------------------------------------------------------------------------------ contact edits, judged


def solver_status(result: str, converged: bool, agreement: float) -> str:
    """The edit report's one-line status: ``converged`` only when the solver succeeded *and* f_δ reads the
    pattern at ĥ; a solver that stopped "successfully" where f_δ does not is said to have stopped there, with
    the share of the pattern it reads; any other Optimistix outcome is named (``result``, see
    :data:`jaxcontact.control.RESULT_NAMES`)."""
    if converged:
        return "converged"
    if result == "successful":
        return f"not converged: stopped where f_δ reads {agreement:.0%} of the pattern"
    return f"not converged: {result.replace('_', ' ')}"


class EventCheck(NamedTuple):
    """One contact event a request adds or removes, and whether the written animation has it.

    ``change``: ``"add"`` (the event must be there) or ``"remove"`` (it must be gone: the leg holds the
    requested state across the run it was in); ``leg``: ``"left"`` / ``"right"``; ``kind``:
    ``"touch-down"`` / ``"lift-off"``; ``frame``: where it was asked for (30 fps); ``found``: the written
    event's frame (``add``), or None; ``realised``."""

    change: str
    leg: str
    kind: str
    frame: int
    found: int | None
    realised: bool


_LEGS, _KINDS = ("left", "right"), {1: "touch-down", -1: "lift-off"}


def requested_events(before, target, tolerance: int = EVENT_TOLERANCE) -> list[tuple[str, int, int, int]]:
    """The contact events a pattern change asks for: ``[(change, leg, kind, frame)]`` with ``change``
    ``"add"`` for each event of ``target`` that ``before`` has no event of that leg and kind within
    ``tolerance`` frames of, and ``"remove"`` for each event of ``before`` that ``target`` lacks likewise (a
    moved event is one of each); ``kind`` +1 touch-down, −1 lift-off; patterns ``(F, 2)`` 0/1."""
    from .metrics import contact_events

    eb, et = contact_events(before), contact_events(target)
    near = lambda e, pool: any(l == e[0] and k == e[1] and abs(f - e[2]) <= tolerance for l, k, f in pool)  # noqa: E731
    out = [("add", l, k, f) for l, k, f in et if not near((l, k, f), eb)]
    out += [("remove", l, k, f) for l, k, f in eb if not near((l, k, f), et)]
    return sorted(out, key=lambda e: (e[3], e[1], e[0]))  # by frame, then leg


class SwingCheck(NamedTuple):
    """One swing of the pattern that the edit asks for (a run of the target's swing frames on ``leg`` that a
    requested lift-off starts or a requested touch-down ends), frames ``start`` to ``stop`` (exclusive):
    ``peak_cm``, the most the written foot's lower joint (ankle or toe) rises above the input's rest height
    over those frames, and ``lifted``, whether that clears :func:`judge_swings`' clearance."""

    leg: str
    start: int
    stop: int
    peak_cm: float
    lifted: bool


def judge_swings(before, target, heights, tolerance: int = EVENT_TOLERANCE, clearance: float | None = None
                 ) -> list[SwingCheck]:
    """Each swing the edit ``before`` → ``target`` asks for, checked for a lifted foot: ``heights (F, 4)``, the
    written animation's foot joints (left ankle, toe, right ankle, toe) above the input's rest heights (cm).
    A swing is lifted when on some frame of it both joints of the leg stand above ``clearance`` (default the
    labelling rule's ε_H, 5 cm), so that the foot leaves the floor by the height test alone. Eq. 2 also reads
    a foot that moves fast along the floor as off it: a heel rocking with the toes raised, or a foot sliding,
    meets the labels and not this (a walk's own swings clear 9–12 cm)."""
    from .control import runs
    from .representation.contacts import EPS_H

    clearance = EPS_H if clearance is None else float(clearance)
    t = np.asarray(target).astype(int)
    h = np.asarray(heights, np.float64)
    if h.shape != (len(t), 4):
        raise ValueError(f"judge_swings: heights must be ({len(t)}, 4), got {h.shape}")
    req = [e for e in requested_events(before, target, tolerance) if e[0] == "add"]
    out = []
    for leg in (0, 1):
        low = np.minimum(h[:, 2 * leg], h[:, 2 * leg + 1])
        for v, a, b in runs(t[:, leg]):
            asked = any(l == leg and ((k == -1 and abs(f - a) <= tolerance) or (k == 1 and abs(f - b) <= tolerance))
                        for _, l, k, f in req)
            if v == 0 and asked:
                peak = float(low[a:b].max())
                out.append(SwingCheck(_LEGS[leg], a, b, peak, peak > clearance))
    return sorted(out, key=lambda c: (c.start, c.leg))


def judge_events(before, target, written, tolerance: int = EVENT_TOLERANCE) -> list[EventCheck]:
    """Each requested event (:func:`requested_events` of ``before`` → ``target``) checked on ``written``, the
    labels of the animation as written (``(F, 2)`` 0/1, the same labelling rule as ``before``):

    * an added event is realised when ``written`` has an event of that leg and kind within ``tolerance``
      frames of it, each written event serving one requested event (nearest first);
    * a removed event is realised when ``written`` holds the target's state on that leg over the whole run
      of the target that contains the event's frame, less ``tolerance`` frames at either end (a removed
      swing: the foot stays planted across it).
    """
    from .control import runs
    from .metrics import contact_events

    b, t, w = (np.asarray(a).astype(int) for a in (before, target, written))
    if not b.shape == t.shape == w.shape or b.ndim != 2 or b.shape[1] != 2:
        raise ValueError(f"judge_events: before, target and written must be one (F, 2) shape, got {b.shape}, {t.shape}, {w.shape}")
    req = requested_events(b, t, tolerance)
    ew = contact_events(w)
    used: set[int] = set()
    checks: dict[int, EventCheck] = {}
    adds = [(i, e) for i, e in enumerate(req) if e[0] == "add"]
    cands = sorted((abs(f - fe), i, j) for i, (_, l, k, f) in adds for j, (lw, kw, fe) in enumerate(ew)
                   if lw == l and kw == k and abs(f - fe) <= tolerance)
    for _, i, j in cands:
        if i not in checks and j not in used:
            used.add(j)
            _, l, k, f = req[i]
            checks[i] = EventCheck("add", _LEGS[l], _KINDS[k], f, ew[j][2], True)
    for i, (change, l, k, f) in enumerate(req):
        if i in checks:
            continue
        if change == "add":
            checks[i] = EventCheck("add", _LEGS[l], _KINDS[k], f, None, False)
            continue
        a, z = next((a, z) for v, a, z in runs(t[:, l]) if a <= min(f, len(t) - 1) < z)
        lo, hi = a + tolerance, z - tolerance
        held = bool(np.all(w[lo:hi, l] == t[min(f, len(t) - 1), l])) if hi > lo else bool(w[f, l] == t[f, l])
        checks[i] = EventCheck("remove", _LEGS[l], _KINDS[k], f, None, held)
    return [checks[i] for i in range(len(req))]


def _judge_written(before, target, clip, feet, rest, tolerance: int):
    """A written edit judged as :class:`EditResult` reports it, from ``clip`` (its encoding, on the input's rig):
    the requested events in its own labels, the same with its feet ``feet`` measured from the input's rest heights
    ``rest (4,)``, and each asked swing (:func:`judge_swings`) → ``(events, events_from_rest, swings)``."""
    from .representation.contacts import contacts_from_rest

    held = np.asarray(contacts_from_rest(clip.positions, feet, rest)).astype(np.float32)
    heights = np.asarray(clip.positions)[:, feet, 1] - rest
    return (judge_events(before, target, clip.contacts, tolerance), judge_events(before, target, held, tolerance),
            judge_swings(before, target, heights, tolerance))


def _rest_drop(clip, feet, rest) -> tuple[float, int]:
    """How far the written foot joints' rest heights fell below the input's ``rest (4,)``: the largest fall (cm)
    and which of the four ``feet`` fell it."""
    from .representation.contacts import foot_rest_heights

    drop = np.asarray(rest) - np.asarray(foot_rest_heights(clip.positions, feet))
    k = int(np.argmax(drop))
    return float(drop[k]), k


def _floor_kept(drop_cm: float) -> bool:
    return bool(drop_cm <= FLOOR_SINK_CM)


@dataclasses.dataclass(frozen=True)
class EditResult:
    """What a contact edit did, judged on the animation it returns.

    Attributes:
        realised: every requested event is in the written animation (and every removed one gone).
        events: one :class:`EventCheck` per requested event.
        tolerance: frames within which an event counts as realised.
        solver: the Eq. 6 solve's outcome (``status``, ``steps``, losses, f_δ's ``agreement`` with the
            pattern, ``reached``, ``converged``: f_δ of the new hip agrees with the pattern; says nothing of
            the written feet).
        target_precision, target_recall: f_δ(ĥ) against the pattern (the paper's measure of the solve).
        label_precision, label_recall: the written animation's labels against the pattern.
        path_mean_cm, path_max_cm: the written root's ground distance from the input's, frame by frame.
        route_max_cm, time_lost_s: its largest distance from the input's route (the polyline, whenever) and
            how much later it arrives along it (:func:`jaxcontact.metrics.route_distance`, ``time_lost``): a
            removed step pauses the walk, so its path is judged by these.
        baselines: the same judgement for ``"no_edit"`` (the input as it is), ``"shifted_start"`` (the
            solve's start decoded as it is, no solve) and, for the ``"feet"`` objective, ``"eq6"`` (the Eq. 6
            solution it starts from, decoded): each ``{"realised", "events_realised", "label_precision",
            "label_recall"}``.
        seconds: the solve's and the decode's wall time.
        realised_on_input_rest, events_on_input_rest: the same judgement on labels of the written animation
            with each foot joint's height measured from the input's rest height
            (:func:`jaxcontact.representation.contacts.contacts_from_rest`) rather than its own: a foot pushed
            below the floor on one frame lowers the written animation's own rest height and so lifts every
            other frame by the rule, which this judgement does not follow.
        rest_drop_cm: how far a foot joint's rest height fell from the input's, the largest of the four (cm; > 0:
            that foot went lower than the input's); sunk_joint: that joint's name.
        swings: one :class:`SwingCheck` per swing the edit asks for (:func:`judge_swings`): whether the written
            foot leaves the floor there by the height test alone, measured from the input's rest heights.
        labels: the written animation's contact labels ``(F, 2)``; target: the pattern asked for;
        predicted: f_δ's states of the solved hip ``(F, 2)``; hip: the solved hip ĥ ``(F, 3)``.
    """

    realised: bool
    events: tuple
    tolerance: int
    solver: dict
    target_precision: float
    target_recall: float | None
    label_precision: float
    label_recall: float | None
    path_mean_cm: float
    path_max_cm: float
    route_max_cm: float
    time_lost_s: float
    baselines: dict
    seconds: float
    realised_on_input_rest: bool
    events_on_input_rest: int
    rest_drop_cm: float
    sunk_joint: str
    swings: tuple
    labels: np.ndarray = dataclasses.field(repr=False)
    target: np.ndarray = dataclasses.field(repr=False)
    predicted: np.ndarray = dataclasses.field(repr=False)
    hip: np.ndarray = dataclasses.field(repr=False)

    @property
    def events_realised(self) -> int:
        return sum(e.realised for e in self.events)

    def missed(self) -> list[EventCheck]:
        return [e for e in self.events if not e.realised]

    @property
    def lifted(self) -> bool:
        """Every swing the edit asks for lifts the written foot (true when it asks for none)."""
        return all(c.lifted for c in self.swings)

    @property
    def floor_kept(self) -> bool:
        """No foot joint's rest height fell more than ``FLOOR_SINK_CM`` below the input's: no foot through the floor."""
        return _floor_kept(self.rest_drop_cm)

    @property
    def holds(self) -> bool:
        """The edit as a viewer would see it: every requested event in the written animation's labels, with
        its feet measured from its own rest heights and from the input's, every asked swing lifted, and no
        foot sunk through the input's floor."""
        return self.realised and self.realised_on_input_rest and self.lifted and self.floor_kept

    def to_dict(self) -> dict:
        """JSON-ready (non-finite numbers as None)."""
        d = {k: getattr(self, k) for k in ("realised", "tolerance", "target_precision", "target_recall",
                                           "label_precision", "label_recall", "path_mean_cm", "path_max_cm",
                                           "route_max_cm", "time_lost_s", "seconds", "realised_on_input_rest",
                                           "events_on_input_rest", "rest_drop_cm", "sunk_joint", "floor_kept")}
        d["events_requested"] = len(self.events)
        d["events_realised"] = self.events_realised
        d["requested_events"] = [{"change": e.change, "leg": e.leg, "kind": e.kind, "frame": e.frame}
                                 for e in self.events]
        d["realised_events"] = [e._asdict() for e in self.events if e.realised]
        d["swings"] = [c._asdict() for c in self.swings]
        d["swings_lifted"] = sum(c.lifted for c in self.swings)
        d["lifted"], d["holds"] = self.lifted, self.holds
        from .representation.contacts import EPS_H

        d["swing_clearance_cm"] = EPS_H  # judge_swings' clearance, as edit_motion judges
        d["floor_sink_tolerance_cm"] = FLOOR_SINK_CM
        d["solver"] = dict(self.solver)
        d["baselines"] = self.baselines
        return json_safe(d)



def _pattern(contacts, base: np.ndarray, source: str) -> np.ndarray:
    """The target pattern: an ``(F, 2)`` array, or a function of the input's labels (``control.switch_legs``)."""
    from .control import check_pattern

    target = contacts(base) if callable(contacts) else contacts
    return check_pattern(target, len(base), source)


def edit_motion(motion, contacts, *, lam: float = 1e-3, sigma: float = 1.0, smoothing: float = 3.0,
                start: str = "shift", solver: str = "lm", max_steps: int = 1024, objective: str = "fdelta",
                feet_steps: int | tuple[int, int] | None = None, feet_lam: float | None = None, feet_stop: bool = True,
                feet_stance: str | None = None, feet_path: str | None = None, feet_mu: float | None = None,
                feet_floor: str | None = None, feet_swing: str | None = None, feet_frames: str | None = None,
                feet_swing_weight: float | None = None, feet_other_swings: float | None = None,
                feet_settings: str = "by-edit", tolerance: int = EVENT_TOLERANCE, lock_feet: bool = False,
                rules=None, model=None, fdelta=None, baselines: bool = True, source: str | None = None,
                progress: Callable[[str, int, int], None] | None = None, skeleton_map: dict | None = None,
                units=None) -> tuple[Motion, EditResult]:
    """A contact edit without a reference motion: the hip solved by Eq. 6 (through f_δ) for the pattern
    ``contacts`` (with the ``"feet"`` objective, then the hip and the latents solved for the decoded
    animation's own feet), the motion decoded along it, and the result judged per requested event on the
    contact labels of the returned animation.

    Args:
        motion: a :class:`Motion` or BVH path on any skeleton :func:`onto_model` reads (``skeleton_map`` and
            ``units`` for it), at least one window long; the edit is written on its rig and judged there.
        contacts: the target pattern ``(F, 2)`` 0/1 at 30 fps (left, right), or a function of the motion's
            own labels that gives one (``jaxcontact.control.switch_legs``,
            ``functools.partial(jaxcontact.control.add_steps, n=2)``).
        lam, sigma, smoothing, start, solver, max_steps: the Eq. 6 solve (:func:`jaxcontact.control.edit_hip`).
            With ``start="shift"`` (the default, a departure) a pattern that removes a step pauses the walk
            there first (:func:`jaxcontact.control.pause_frames`, :func:`~jaxcontact.control.paused_hip`);
            ``start="input"`` with ``smoothing=0`` is the paper's problem, from the input's own hip.
        objective: ``"fdelta"``, the paper's Eq. 6 alone (f_δ of the edited hip asked for the pattern);
            ``"feet"`` (a departure), Eq. 6 and then the animation's own soft contact labels asked for it, over
            the hip and each window's latent (:mod:`jaxcontact.control.feet`), ``feet_steps`` Adam steps: a
            count, or a pair ``(walking, paused)`` whose second is taken when the pattern removes a step and the
            walk pauses (:func:`jaxcontact.control.pause_frames`); default ``(FEET_STEPS, FEET_STEPS_PAUSED)``
            (:data:`~jaxcontact.control.feet.FEET_STEPS`).
        feet_lam: the path's weight λ in the feet objective (default
            :data:`~jaxcontact.control.feet.FEET_PATH_WEIGHT`, chosen on validation walks; Eq. 6's is ``lam``).
        feet_stance: the feet objective's stance term (default
            :data:`~jaxcontact.control.feet.FEET_STANCE_LOSS`; :data:`~jaxcontact.control.feet.FEET_STANCE_LOSSES`).
        feet_path: the path the feet objective's path term keeps (default
            :data:`~jaxcontact.control.feet.FEET_PATH`, the integrated hip's; ``"written"``, the written root's
            ground path: :data:`~jaxcontact.control.feet.FEET_PATHS`).
        feet_mu: the weight μ of the feet's slide in the feet objective (default
            :data:`~jaxcontact.control.feet.FEET_SKATING_WEIGHT`).
        feet_floor: what the feet objective's height test measures from (default
            :data:`~jaxcontact.control.feet.FEET_FLOOR`; :data:`~jaxcontact.control.feet.FEET_FLOORS`): ``"own"``, each
            foot joint's lowest height over the decoded frames (the solve can move it), or ``"kept"``, the input's
            rest heights (of its own animation, or of its decode along the paused hip where the walk pauses), fixed, a foot below them and a stance foot above them penalised.
        feet_swing: the feet objective's swing term (default :data:`~jaxcontact.control.feet.FEET_SWING_LOSS`;
            :data:`~jaxcontact.control.feet.FEET_SWING_LOSSES`, :func:`~jaxcontact.control.feet.swing_miss`).
        feet_swing_weight: the swing term's weight near the requested events (default
            :data:`~jaxcontact.control.feet.FEET_SWING_WEIGHT`).
        feet_other_swings: with ``feet_frames="all"``, the swing term's weight on the walk's other swings (default
            :data:`~jaxcontact.control.feet.FEET_OTHER_SWINGS_WEIGHT`).
        feet_frames: the frames the feet objective asks for the pattern (default
            :data:`~jaxcontact.control.feet.FEET_FRAMES`): ``"events"``, those near a requested event
            (:func:`~jaxcontact.control.feet.edit_weight`), ``"all"``, every frame, or ``"stances"``, every
            stance frame and the swing frames near a requested event.
        feet_settings: where the seven options above (``feet_stance`` to ``feet_frames``) come from when left None:
            ``"by-edit"`` (the default), :data:`~jaxcontact.control.feet.FEET_ADDED_STEPS` where the pattern only
            adds steps (:func:`~jaxcontact.control.feet.adds_steps`; chosen on validation walks, judged by
            ``EditResult.holds``), :data:`~jaxcontact.control.feet.FEET_PAUSED_EDITS` (the defaults named above
            with the input's floor kept) where the walk pauses (a removed step,
            :func:`~jaxcontact.control.pause_frames`), :data:`~jaxcontact.control.feet.FEET_OTHER_EDITS` (the same
            with the written path and the log swing term) for every other pattern; ``"default"``, the defaults
            named above for every pattern (their own floor lets a foot sink through the input's, so their edits
            rarely hold). The report's ``solver["feet_settings"]`` says which
            were used (``"added steps"``, ``"paused walk"``, ``"other edits"`` or ``"default"``).
        feet_stop: judge the written animation before the feet solve and after every :data:`FEET_CHECK_EVERY`
            of its steps (as the result is judged), and stop once it realises every requested event with its
            feet skating (Fv) at most :data:`FEET_STOP_SKATING` times the input's, instead of taking all
            ``feet_steps`` (the default since 2026-12-24, chosen on validation walks: at least as many edits
            realised, paths as close or closer, fewer steps; ``experiments/results/control/edit-events/``).
            The result is the judgement that realised every event with the least foot skating (the one it
            stopped at, when it stopped; before 2026-12-24 the solve's last state, or the first realising
            judgement when the last lost the edit), or the last state when none realised it. A judgement
            realises the edit when its own labels and its feet measured from the input's rest heights both show
            every event, every asked swing lifts the foot and no foot joint's rest height fell more than
            :data:`FLOOR_SINK_CM` below the input's (``EditResult.holds``; since 2026-12-25: before, its own labels
            alone, which a foot pushed through the floor or a heel rocking on the floor satisfies; the floor
            condition since 2026-12-25, later).
        tolerance: frames within which a requested event counts as realised.
        lock_feet: plant the written animation's feet by IK on its own stance frames (its contact labels;
            :func:`jaxcontact.representation.footlock.lock_motion` with its defaults, as ``jaxcontact lock-feet``;
            a post-process, not the paper's method) before it is judged: the events, labels and path reported
            are the locked animation's. Locked on the requested pattern instead, the IK pulled feet that the
            solve had left swinging near an event and moved the ankles faster on stance frames than unlocked.
        rules: :class:`InferenceRules` (default: the manifold's own).
        model, fdelta: the manifold and f_δ (default: the bundled ones).
        baselines: also judge the input as it is and the solve's start decoded without a solve.
        source: what errors call the motion (default: its path, or "the input motion").
        progress: called as ``progress(stage, done, total)`` before and after each stage.

    Returns:
        ``(edited motion, EditResult)``. ``EditResult.realised`` is False when any requested event is not in
        the written animation, whatever the solver says.
    """
    from . import control
    from .fdelta import predict as fdelta_predict
    from .metrics import clip_foot_skating, contact_precision_recall, route_distance, time_lost
    from .representation.clip import encode_motion

    lam, sigma, smoothing = (check_number(k, v) for k, v in (("lam", lam), ("sigma", sigma), ("smoothing", smoothing)))
    if start not in control.STARTS:
        raise ValueError(f"start must be one of {control.STARTS}, got {start!r}")
    if start == "shift" and smoothing == 0:
        raise ValueError("start 'shift' needs smoothing > 0; the paper's per-frame problem starts from the input "
                         "(start 'input')")
    if solver not in control.SOLVERS:
        raise ValueError(f"solver must be one of {control.SOLVERS}, got {solver!r}")
    check_count("max_steps", max_steps)
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if objective == "feet" and smoothing == 0:
        raise ValueError("objective 'feet' searches smooth hip changes: it needs smoothing > 0")
    if isinstance(feet_steps, tuple) and len(feet_steps) != 2:
        raise ValueError(f"feet_steps must be a count or a pair (walking, paused) of counts, got {feet_steps!r}")
    for count in feet_steps if isinstance(feet_steps, tuple) else () if feet_steps is None else (feet_steps,):
        check_count("feet_steps", count, 0)
    from .control.feet import (FEET_PATH_WEIGHT, FEET_SETTINGS, FEET_SKATING_WEIGHT, check_floor, check_frames,
                               check_path, check_stance, check_swing)

    feet_lam = FEET_PATH_WEIGHT if feet_lam is None else check_number("feet_lam", feet_lam)
    feet_mu = FEET_SKATING_WEIGHT if feet_mu is None else check_number("feet_mu", feet_mu)

    # the options given are checked before any work; those left None are the pattern's settings, known once the
    # pattern is (FEET_ADDED_STEPS where it only adds steps, FEET_PAUSED_EDITS where the walk pauses, else
    # FEET_OTHER_EDITS; the FEET_* defaults for "default")
    given = {"feet_stance": feet_stance, "feet_path": feet_path, "feet_floor": feet_floor, "feet_swing": feet_swing,
             "feet_frames": feet_frames, "feet_swing_weight": feet_swing_weight, "feet_other_swings": feet_other_swings}
    checks = {"feet_stance": check_stance, "feet_path": check_path, "feet_floor": check_floor,
              "feet_swing": check_swing, "feet_frames": check_frames, "feet_swing_weight": lambda v, k: check_number(k, v),
              "feet_other_swings": lambda v, k: check_number(k, v)}
    given = {k: v if v is None else checks[k](v, k) for k, v in given.items()}
    check_choice("feet_settings", feet_settings, FEET_SETTINGS)
    check_count("tolerance", tolerance, 0, what="a whole number of frames")
    say = progress or (lambda stage, done, total: None)
    model, rules = _resolve(model, "manifold", rules)
    fdelta = _bundled("fdelta") if fdelta is None else fdelta
    original, source = _as_motion(motion, "input", source)
    on = onto_model(original, model, source, min_frames=model.window, skeleton_map=skeleton_map, units=units)
    clip = on.clip
    profile = on.match.profile()  # the input's own rig: its labels are the ground truth, the output's judged alike

    def labels_of(m: Motion):
        return encode_motion(m, profile, source=source)

    own = labels_of(original) if on.retargeted else clip
    base = own.contacts.astype(np.float32)
    from .representation.contacts import foot_rest_heights

    feet_idx = own.joint_index().feet  # the written feet's heights are also measured from the input's rest heights
    rest_in = np.asarray(foot_rest_heights(own.positions, feet_idx))
    target = _pattern(contacts, base, source)
    # a removed step plants both feet for about a swing: the walk pauses there (the path Eq. 6 and the feet
    # objective keep is the paused one; the route stays, the arrival is later). Part of this project's start;
    # the paper's (start "input") edits the input's own hip
    pause = control.pause_frames(base, target) if start != "input" else np.zeros(len(target), bool)
    path = np.asarray(control.paused_hip(clip.hip, pause)) if pause.any() else clip.hip
    from .control.feet import FEET_ADDED_STEPS, FEET_DEFAULTS, FEET_OTHER_EDITS, FEET_PAUSED_EDITS, adds_steps

    # the feet objective's settings: the pattern is read for them only where that objective runs
    settings = ("default" if objective != "feet" or feet_settings == "default"
                else "added steps" if adds_steps(base, target) else "paused walk" if pause.any() else "other edits")
    defaults = {"added steps": FEET_ADDED_STEPS, "paused walk": FEET_PAUSED_EDITS, "other edits": FEET_OTHER_EDITS,
                "default": FEET_DEFAULTS}[settings]
    feet_stance, feet_path, feet_floor, feet_swing, feet_frames, feet_swing_weight, feet_other_swings = (
        defaults[k] if v is None else v for k, v in given.items())

    stages = 3 if baselines else 2
    say("solving Eq. 6", 0, stages)
    t0 = time.perf_counter()
    if feet_steps is None:
        from .control.feet import FEET_STEPS, FEET_STEPS_PAUSED

        feet_steps = (FEET_STEPS, FEET_STEPS_PAUSED)
    if isinstance(feet_steps, tuple):
        feet_steps = feet_steps[1] if pause.any() else feet_steps[0]
    from .core import exported

    # the two large programs through exported.call: traced once per machine where the command line keeps them
    feats, h_hat, predicted, rep = exported.call(control.edit_contacts, model, fdelta, clip.features, clip.hip, target,
                                                 lam, sigma, path=path,
                                                 static=dict(smoothing=smoothing, start=start, solver=solver,
                                                             max_steps=int(max_steps)))
    feet_loss, eq6_labels, out = None, None, None
    if objective == "feet":  # from the Eq. 6 solution, the animation's own feet asked for the pattern
        from .control import feet as ft

        if baselines:  # the Eq. 6 solution as it would be written, for the report
            eq6_labels = labels_of(_written(model, on, np.asarray(feats), np.asarray(h_hat), rules)).contacts
        near = ft.edit_weight(len(target), [e[3] for e in requested_events(base, target, tolerance)])
        weight = {"events": near, "all": np.ones_like(near),
                  "stances": np.where(target > 0.5, 1.0, near).astype(np.float32)}[feet_frames]
        swing_w = np.where(near > 0, feet_swing_weight, feet_other_swings).astype(np.float32)  # (F, 2)
        mus, state = ft.feet_init(model, clip.features, clip.hip, smoothing)
        # the root path to keep: the input's own, or, where the walk pauses, the paused hip's decoded
        # the feet's rest heights as the input decodes (the paused hip's where the walk pauses), held fixed
        rest = (ft.rest_heights(model, ft.decode_latents(model, mus, path) if pause.any() else clip.features, path, rules)
                if feet_floor == "kept" else None)
        p_ref = (ft.path_reference(model, ft.decode_latents(model, mus, path) if pause.any() else clip.features,
                                   path, rules) if feet_path == "written" else None)
        chunk = 20  # steps a compiled call: the progress bar moves, one program per clip length
        h_start = h_hat
        fv_input = clip_foot_skating(own) if feet_stop else None
        judged = {}  # the last judgement's solve state and written animation: reused when the solve stops there
        best = {}  # the judgement that realised every event with the least foot skating: the result, if any did

        def write_now():
            hh, ff = ft.feet_result(model, fdelta, mus, h_start, state, smoothing)
            motion = _written(model, on, np.asarray(ff), np.asarray(hh), rules)
            labels = labels_of(motion)
            # realised as the result is judged: by the animation's own labels and with its feet measured from the
            # input's rest heights (a foot pushed through the floor lifts the rest of its frames off its own)
            # and every asked swing lifting the foot off the floor, no foot sunk through it (EditResult.holds)
            ev, ev_held, sw = _judge_written(base, target, labels, feet_idx, rest_in, tolerance)
            judged.update(steps=int(state.steps), hip=hh, feats=ff, motion=motion, clip=labels,
                          realised=(all(e.realised for e in ev + ev_held) and all(c.lifted for c in sw)
                                    and _floor_kept(_rest_drop(labels, feet_idx, rest_in)[0])),
                          fv=clip_foot_skating(labels))
            if judged["realised"] and (not best or judged["fv"] < best["fv"]):
                best.clear()
                best.update(judged)
            return labels

        def realised_now():  # the written animation of the solve as it stands, judged as the result is (its
            # labels and Fv on the floor its own encoding finds: the model side's positions, floor at y = 0,
            # give another Fv)
            write_now()
            return judged["realised"] and judged["fv"] <= FEET_STOP_SKATING * fv_input

        # with feet_stop, judged before the first step too: an edit Eq. 6 already realises is not solved again
        stop = feet_stop and realised_now()
        while int(state.steps) < feet_steps and not stop:
            say("feet solve", int(state.steps), feet_steps)
            n = min(chunk, feet_steps - int(state.steps))
            state, feet_loss = exported.call(ft.feet_steps, model, fdelta, mus, path, target, h_start, state, feet_lam,
                                             sigma, weight=weight, p_ref=p_ref, mu=feet_mu, rest=rest,
                                             swing_weight=swing_w,
                                             static=dict(steps=n, smoothing=smoothing, rules=rules, stance=feet_stance,
                                                         path=feet_path, swing=feet_swing))
            if feet_stop and int(state.steps) % FEET_CHECK_EVERY == 0 and int(state.steps) < feet_steps:
                stop = realised_now()
        say("feet solve", feet_steps, feet_steps)
        if judged.get("steps") != int(state.steps):
            write_now()
        if best:
            judged = best  # of the judgements that realised the edit, the one whose feet skate least (where the
            # solve stopped, if it stopped at the bound; else the whole solve's, or one on the way)
        h_hat, feats, out, written = judged["hip"], judged["feats"], judged["motion"], judged["clip"]
        feet_done = judged["steps"]  # the steps of the state that is the result
        predicted = fdelta_predict(fdelta, h_hat)
    h_hat = np.asarray(h_hat)
    say("decoding", 1, stages)
    if out is None:
        out = _written(model, on, np.asarray(feats), h_hat, rules)
        written = labels_of(out)
    if lock_feet:  # the legs planted by IK on the written animation's own stances, on the input's rig and units
        from .representation.footlock import lock_profile_motion

        out = lock_profile_motion(out, profile, written.contacts)
        written = labels_of(out)
    seconds = time.perf_counter() - t0
    events, events_held, swings = _judge_written(base, target, written, feet_idx, rest_in, tolerance)
    rest_drop, sunk = _rest_drop(written, feet_idx, rest_in)
    tgt = [target.astype(bool)]
    c_pred = contact_precision_recall([np.asarray(predicted)], tgt)
    c_lab = contact_precision_recall([written.contacts], tgt)
    d = np.linalg.norm(written.encoded.root_pos[:, [0, 2]] - own.encoded.root_pos[:, [0, 2]], axis=-1)

    def baseline(labels):
        ev = judge_events(base, target, labels, tolerance)
        c = contact_precision_recall([labels], tgt)
        return {"realised": all(e.realised for e in ev), "events_realised": sum(e.realised for e in ev),
                "label_precision": c.precision, "label_recall": c.recall}

    base_rows = {}
    if baselines:
        say("baselines", 2, stages)
        base_rows["no_edit"] = baseline(own.contacts)
        if smoothing > 0 and start == "shift":
            h0 = np.asarray(control.shifted_start(fdelta, path, target))
            f0 = np.asarray(control.decode_along_jit(model, clip.features, clip.hip, h0))
            base_rows["shifted_start"] = baseline(labels_of(_written(model, on, f0, h0, rules)).contacts)
        if eq6_labels is not None:
            base_rows["eq6"] = baseline(eq6_labels)
    name = control.RESULT_NAMES[int(rep.result)]
    solver_report = {"status": solver_status(name, bool(rep.converged), float(rep.agreement)),
                     "result": name, "steps": int(rep.steps), "loss_before": float(rep.loss_before),
                     "loss_after": float(rep.loss_after), "agreement": float(rep.agreement),
                     "reached": bool(rep.reached), "converged": bool(rep.converged), "lam": lam, "sigma": sigma,
                     "smoothing": smoothing, "start": start, "solver": solver, "objective": objective,
                     "feet_steps": feet_done if objective == "feet" else 0,
                     "feet_loss": None if feet_loss is None else float(feet_loss), "lock_feet": bool(lock_feet),
                     "feet_stance": feet_stance if objective == "feet" else None,
                     "feet_path": feet_path if objective == "feet" else None,
                     "feet_floor": feet_floor if objective == "feet" else None,
                     "feet_swing": feet_swing if objective == "feet" else None,
                     "feet_frames": feet_frames if objective == "feet" else None,
                     "feet_swing_weight": feet_swing_weight if objective == "feet" else None,
                     "feet_other_swings": feet_other_swings if objective == "feet" else None,
                     "feet_settings": settings if objective == "feet" else None}
    result = EditResult(realised=all(e.realised for e in events), events=tuple(events),
                        tolerance=int(tolerance), solver=solver_report, target_precision=c_pred.precision,
                        target_recall=c_pred.recall, label_precision=c_lab.precision, label_recall=c_lab.recall,
                        path_mean_cm=float(d.mean()), path_max_cm=float(d.max()),
                        route_max_cm=float(route_distance(written.encoded.root_pos, own.encoded.root_pos).max()),
                        time_lost_s=time_lost(written.encoded.root_pos, own.encoded.root_pos), baselines=base_rows,
                        seconds=seconds, realised_on_input_rest=all(e.realised for e in events_held),
                        events_on_input_rest=sum(e.realised for e in events_held), rest_drop_cm=rest_drop,
                        sunk_joint=own.motion.skeleton.names[feet_idx[sunk]],
                        swings=tuple(swings),
                        labels=written.contacts, target=target, predicted=np.asarray(predicted), hip=h_hat)
    return out, result

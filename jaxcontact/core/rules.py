"""The rules a model is run by at inference, in one place: :class:`InferenceRules`.

A trained model's weights fix what it computes; a few choices made when it runs do not come from the
weights, and the paper makes each of them one way:

* ``drift_gain``: the velocity reconstruction's pull of each integrated step towards the predicted
  positions (0, the paper's rule: the plain prefix sum of the velocities);
* ``trajectory_dial``, ``contact_dial``: what the trajectory and contact weights of a style transfer
  interpolate (``"code"``, the paper's rule: its codes z_tj and z_ct);
* ``style_dial``: what the style weight moves besides the style codes (``"code"``, the paper's rule: the
  codes z_s alone);
* ``slow_frames``: the moving average the ``"path"``, ``"gait"`` and ``"timing"`` dials split the hip with;
* ``mode``: how features become joint rotations (``"velocity"``, the paper's: integrated velocities);
* ``content_detail``: how much of what the manifold cannot represent of the content a style transfer adds
  back to its output (0, the paper's rule: the output is D(z, H) alone);
* ``detail_legs``: which part of that detail the legs get (``"all"``, as the rest of the body);
* ``style_limbs``: where the style reaches the arms and legs (``"always"``, the paper's rule).

A bundled model file carries the rules its held-out numbers were measured with (its ``drift_gain`` and
dial keys); :func:`jaxcontact.pipeline.model_rules` reads them from a loaded model, and
``InferenceRules.paper()`` gives the paper's, which ``--paper-rules`` maps to on the command line.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from .checks import check_choice, shown
from .xp import asarray as _asarray
from .xp import is_jax

__all__ = ["InferenceRules", "PAPER_RULES", "RUN_RULES", "EXPORT_RULES", "TRAJECTORY_DIALS", "CONTACT_DIALS", "STYLE_DIALS",
           "STYLE_LIMBS", "DETAIL_LEGS",
           "RECONSTRUCTION_MODES"]

TRAJECTORY_DIALS = ("code", "path", "anchored")
CONTACT_DIALS = ("code", "gait", "timing")
STYLE_DIALS = ("code", "gait")
STYLE_LIMBS = ("always", "walking")
DETAIL_LEGS = ("all", "slow", "none")
RECONSTRUCTION_MODES = ("rotation", "position", "velocity")
PAPER_RULES = "drift gain 0, the code dials, velocity reconstruction"  # InferenceRules.paper() in words
# the rules a command running each kind of model can set, and those an exported file of it is given
RUN_RULES = {"manifold": ("mode", "drift_gain"),
             "transfer": ("drift_gain", "trajectory_dial", "contact_dial", "style_dial", "content_detail", "detail_legs",
                          "style_limbs")}
EXPORT_RULES = {"manifold": ("drift_gain",), "transfer": ("drift_gain", "trajectory_dial", "contact_dial")}


_DEFAULT = "default: the model's own, which its file carries"


def _rule(default, flag: str | None = None, help: str = "", **argparse_kw):
    """A field of :class:`InferenceRules` with its command-line flag (None: no flag), help and argparse
    keywords, read by the command line's parser, so each rule is named once."""
    return dataclasses.field(default=default, metadata={"flag": flag, "help": help, **argparse_kw})


@jax.tree_util.register_static
@dataclasses.dataclass(frozen=True)
class InferenceRules:
    """How a model is run (static: no leaves, hashable, so it can be a ``jit`` argument as it is).

    Attributes:
        drift_gain: velocity mode's drift gain in [0, 1] (0: the paper's rule); :meth:`integrate_steps`
            applies it.
        trajectory_dial: ``"code"`` (the paper's), ``"path"`` or ``"anchored"`` (departures).
        contact_dial: ``"code"`` (the paper's), ``"gait"`` or ``"timing"`` (departures).
        style_dial: ``"code"`` (the paper's) or ``"gait"`` (a departure).
        slow_frames: the moving average's length for the split dials (odd, frames at 30 fps).
        mode: the reconstruction mode, ``"velocity"`` (the paper's), ``"position"`` or ``"rotation"``.
        content_detail: in [0, 1], the share of the content's detail a style transfer adds to its output
            (0: the paper's rule; see :mod:`jaxcontact.transfer.api`).
        detail_legs: the legs' share of that detail: ``"all"`` (as the rest of the body), ``"slow"`` (its moving
            average over ``slow_frames``) or ``"none"``.
        style_limbs: ``"always"`` (the paper's) or ``"walking"`` (a departure: in a window where the content does
            not walk the arms and legs keep the content's, the spine its motion in the output's mean pose).
    """

    drift_gain: float = _rule(
        0.0, "--drift-gain", "velocity mode: pull each integrated step towards the predicted positions by K in "
        f"[0, 1] (0 is the paper's rule; {_DEFAULT})", type=float, metavar="K")
    trajectory_dial: str = _rule(
        "code", "--trajectory-dial", "what --trajectory-weight interpolates: code, the paper's trajectory code z_tj; "
        "path, only the slow part of the hip (its moving average over about a gait cycle), from the generator's, the "
        "gait staying the content's (a departure); anchored, the same from the content's own slow part, so the path "
        f"stays the content's at weight 0 (a departure; {_DEFAULT})", choices=TRAJECTORY_DIALS)
    contact_dial: str = _rule(
        "code", "--contact-dial", "what --contact-weight interpolates: code, the paper's contact-timing code z_ct; "
        "gait, only what the hip's moving average leaves (each step's surge, sway and turn, from which f_δ reads the "
        "contacts), the path and the codes staying the content's (a departure); timing, the same two gaits "
        "registered in time by their gait phase before they are blended, so that the steps fall between the two "
        f"motions' times (a departure; {_DEFAULT})", choices=CONTACT_DIALS)
    slow_frames: int = _rule(31)
    mode: str = _rule("velocity", "--mode", f"how features become joint rotations (velocity is the paper's; {_DEFAULT})",
                      choices=RECONSTRUCTION_MODES)
    style_dial: str = _rule(
        "code", "--style-dial", "what --style-weight moves besides the style codes: code, nothing (the paper's); "
        "gait, the hip's fast part (each step's surge, sway and turn) towards the style motion's, re-timed into the "
        f"output's own steps and adding no path (a departure; {_DEFAULT})", choices=STYLE_DIALS)
    content_detail: float = _rule(
        0.0, "--content-detail", "add D in [0, 1] of the content's detail to the output: what the manifold cannot "
        "represent of the content (the content less its own projection, x_c - D(mu(x_c), h_c)), so that a kick or a "
        "wave the decoder smooths away is kept; scaled by 1 - the contact weight, whose steps are not the content's "
        f"(0 is the paper's rule; a departure; {_DEFAULT})", type=float, metavar="D")
    detail_legs: str = _rule(
        "all", "--detail-legs", "which part of the content's detail (--content-detail) the legs get: all, as the rest "
        "of the body; slow, only its moving average over about a gait cycle, so that the legs' fast movement, the gait "
        "in which much of a walking style lives, stays the generator's while the decoder's bias in their posture is "
        f"still taken out; none (a departure with --content-detail; {_DEFAULT})", choices=DETAIL_LEGS)
    style_limbs: str = _rule(
        "always", "--style-limbs", "where the style reaches the arms and legs: always (the paper's); walking, only in "
        "the windows where the content walks (a steady gait in f_δ's contacts of its hip while it travels), elsewhere "
        "the limbs keep the content's own and the spine and head the content's motion in the output's mean pose, so "
        f"that a kick, a punch or a bow is kept and the style shows in the posture (a departure; {_DEFAULT})", choices=STYLE_LIMBS)

    def __post_init__(self):
        g = self.drift_gain
        if isinstance(g, bool) or not isinstance(g, (int, float)) or not math.isfinite(g) or not 0.0 <= g <= 1.0:
            raise ValueError(f"drift_gain must be in [0, 1], got {shown(g)}")
        object.__setattr__(self, "drift_gain", float(g))
        d = self.content_detail
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not math.isfinite(d) or not 0.0 <= d <= 1.0:
            raise ValueError(f"content_detail must be in [0, 1], got {shown(d)}")
        object.__setattr__(self, "content_detail", float(d))
        for name, allowed in (("trajectory_dial", TRAJECTORY_DIALS), ("contact_dial", CONTACT_DIALS),
                              ("style_dial", STYLE_DIALS), ("mode", RECONSTRUCTION_MODES), ("style_limbs", STYLE_LIMBS),
                              ("detail_legs", DETAIL_LEGS)):
            check_choice(name, getattr(self, name), allowed)
        s = self.slow_frames
        if isinstance(s, bool) or not isinstance(s, int) or s < 1 or s % 2 == 0:
            raise ValueError(f"slow_frames must be a positive odd number of frames, got {shown(s)}")

    @classmethod
    def paper(cls) -> "InferenceRules":
        """The paper's rules (:data:`PAPER_RULES` in words)."""
        return cls()

    @classmethod
    def flags(cls) -> dict[str, str]:
        """``{field: command-line flag}`` of the rules a command can set (all but ``slow_frames``)."""
        return {f.name: f.metadata["flag"] for f in dataclasses.fields(cls) if f.metadata.get("flag")}

    @classmethod
    def from_record(cls, record: dict) -> "InferenceRules":
        """The rules a record (a result file, a report, a model card's held-out numbers) names, the paper's
        for the fields it leaves out."""
        return cls(**{f.name: record[f.name] for f in dataclasses.fields(cls) if f.name in record})

    def replace(self, **changes) -> "InferenceRules":
        """These rules with some fields changed; ``None`` values keep the field as it is."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def departures(self) -> list[str]:
        """How these rules depart from the paper's, one phrase each (empty for the paper's)."""
        out = []
        if self.drift_gain:
            out.append(f"velocity reconstruction with drift gain {self.drift_gain:g} (the paper: 0)")
        if self.trajectory_dial != "code":
            out.append(f"the {self.trajectory_dial!r} trajectory dial (the paper interpolates z_tj)")
        if self.contact_dial != "code":
            out.append(f"the {self.contact_dial!r} contact dial (the paper interpolates z_ct)")
        if self.style_dial != "code":
            out.append(f"the {self.style_dial!r} style dial (the paper interpolates z_s alone)")
        if self.mode != "velocity":
            out.append(f"{self.mode}-based reconstruction (the paper's is velocity-based)")
        if self.content_detail:
            legs = {"all": "", "slow": ", the legs its slow part only", "none": ", not to the legs"}[self.detail_legs]
            out.append(f"{self.content_detail:g} of the content's detail added to the output{legs} (the paper: D(z, H) "
                       "alone)")
        if self.style_limbs != "always":
            out.append("where the content does not walk, its limbs and its spine's motion kept (the paper styles the whole body)")
        return out

    def describe(self) -> str:
        """One phrase naming the rules a table row needs: gain and dials (the style dial and the mode where they
        are not the paper's)."""
        style = f", style dial {self.style_dial}" if self.style_dial != "code" else ""
        mode = f"; {self.mode} reconstruction" if self.mode != "velocity" else ""
        detail = f"; content detail {self.content_detail:g}" if self.content_detail else ""
        if self.content_detail and self.detail_legs != "all":
            detail += f", legs {self.detail_legs}"
        limbs = f"; style limbs {self.style_limbs}" if self.style_limbs != "always" else ""
        return (f"drift gain k = {self.drift_gain:g}; trajectory dial {self.trajectory_dial}, contact dial "
                f"{self.contact_dial}{style}{mode}{detail}{limbs}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def integrate_steps(self, world, steps, xp):
        """The velocity mode's path of each joint: ``world`` (..., F, J, 3), the predicted positions, and
        ``steps`` (..., F, J, 3), the world-frame velocities, in namespace ``xp``. With drift gain 0 (the
        paper's rule) the prefix sum from the first frame, ``p_{t+1} = p_t + s_t``; with k > 0 each integrated
        step pulled towards the predicted position, ``p_{t+1} = (1 − k)(p_t + s_t) + k·ŵ_{t+1}``, which bounds the
        drift of imperfect velocities (k = 1 gives the predicted positions)."""
        if self.drift_gain == 0.0:
            return world[..., :1, :, :] + xp.concat(
                [xp.zeros_like(steps[..., :1, :, :]), xp.cumulative_sum(steps[..., :-1, :, :], axis=-3)], axis=-3)
        return _pulled_path(world, steps, self.drift_gain, xp)

    def reconstruction(self) -> dict:
        """The two fields that decide how features become an animation (``mode`` and the drift gain), as a
        report lists them."""
        return {"mode": self.mode, "drift_gain": self.drift_gain}


def _pulled_path(world, steps, k: float, xp):
    """p_0 = ŵ_0, p_{t+1} = (1 − k)(p_t + s_t) + k·ŵ_{t+1} over the frames of ``world`` and ``steps``
    ``(..., F, J, 3)``: a scan over frames in JAX; elsewhere all frames at once, p_t = Σ_{i≤t} (1 − k)^{t−i} u_i
    with u_0 = ŵ_0 and u_i = (1 − k)·s_{i−1} + k·ŵ_i, one product with the decay matrix (its powers at most 1)."""
    if is_jax(xp):

        def step(p, x):
            s_t, target = x
            p = (1.0 - k) * (p + s_t) + k * target
            return p, p

        s_f = jnp.moveaxis(steps[..., :-1, :, :], -3, 0)  # (F, ..., J, 3)
        tgt = jnp.moveaxis(world[..., 1:, :, :], -3, 0)
        _, path = jax.lax.scan(step, world[..., 0, :, :], (s_f, tgt))
        return jnp.concatenate([world[..., :1, :, :], jnp.moveaxis(path, 0, -3)], axis=-3)
    a = 1.0 - k
    F = world.shape[-3]
    u = xp.concat([world[..., :1, :, :], a * steps[..., :-1, :, :] + k * world[..., 1:, :, :]], axis=-3)
    lag = np.arange(F)[:, None] - np.arange(F)[None, :]
    decay = _asarray(xp, np.where(lag >= 0, a ** np.clip(lag, 0, None), 0.0), dtype=world.dtype)
    return xp.moveaxis(xp.tensordot(decay, u, axes=([1], [u.ndim - 3])), 0, -3)

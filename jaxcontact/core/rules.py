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
* ``mode``: how features become joint rotations (``"velocity"``, the paper's: integrated velocities).

A bundled model file carries the rules its held-out numbers were measured with (its ``drift_gain`` and
dial keys); :func:`jaxcontact.pipeline.model_rules` reads them from a loaded model, and
``InferenceRules.paper()`` gives the paper's, which ``--paper-rules`` maps to on the command line.
"""

from __future__ import annotations

import dataclasses
import math

import jax

from .checks import shown

__all__ = ["InferenceRules", "TRAJECTORY_DIALS", "CONTACT_DIALS", "STYLE_DIALS", "RECONSTRUCTION_MODES"]

TRAJECTORY_DIALS = ("code", "path", "anchored")
CONTACT_DIALS = ("code", "gait", "timing")
STYLE_DIALS = ("code", "gait")
RECONSTRUCTION_MODES = ("rotation", "position", "velocity")


@jax.tree_util.register_static
@dataclasses.dataclass(frozen=True)
class InferenceRules:
    """How a model is run (static: no leaves, hashable, so it can be a ``jit`` argument as it is).

    Attributes:
        drift_gain: velocity mode's drift gain in [0, 1] (0: the paper's rule).
        trajectory_dial: ``"code"`` (the paper's), ``"path"`` or ``"anchored"`` (departures).
        contact_dial: ``"code"`` (the paper's), ``"gait"`` or ``"timing"`` (departures).
        style_dial: ``"code"`` (the paper's) or ``"gait"`` (a departure).
        slow_frames: the moving average's length for the split dials (odd, frames at 30 fps).
        mode: the reconstruction mode, ``"velocity"`` (the paper's), ``"position"`` or ``"rotation"``.
    """

    drift_gain: float = 0.0
    trajectory_dial: str = "code"
    contact_dial: str = "code"
    slow_frames: int = 31
    mode: str = "velocity"
    style_dial: str = "code"

    def __post_init__(self):
        g = self.drift_gain
        if isinstance(g, bool) or not isinstance(g, (int, float)) or not math.isfinite(g) or not 0.0 <= g <= 1.0:
            raise ValueError(f"drift_gain must be in [0, 1], got {shown(g)}")
        object.__setattr__(self, "drift_gain", float(g))
        for name, allowed in (("trajectory_dial", TRAJECTORY_DIALS), ("contact_dial", CONTACT_DIALS),
                              ("style_dial", STYLE_DIALS), ("mode", RECONSTRUCTION_MODES)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {shown(getattr(self, name))}")
        s = self.slow_frames
        if isinstance(s, bool) or not isinstance(s, int) or s < 1 or s % 2 == 0:
            raise ValueError(f"slow_frames must be a positive odd number of frames, got {shown(s)}")

    @classmethod
    def paper(cls) -> "InferenceRules":
        """The paper's rules: drift gain 0, the code dials, velocity reconstruction."""
        return cls()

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
        return out

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def reconstruction(self) -> dict:
        """The two fields that decide how features become an animation (``mode`` and the drift gain), as a
        report lists them."""
        return {"mode": self.mode, "drift_gain": self.drift_gain}

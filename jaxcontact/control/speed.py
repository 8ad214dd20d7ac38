"""Speed scaling that follows the data (a departure, an option beside the paper's): in walking the share of
frames a foot is planted falls as speed rises (the Bandai-Namco training walks, r ≈ −0.85). The paper's speed
scaling multiplies the hip's ground speed and lets the manifold decode the legs; this module holds the
stance-share–speed relation fitted on the training walks, so that a scaled walk can be asked for the stance
share a real walk at that speed has (:func:`jaxcontact.project_motion` with ``stance="fit"``: each leg's
stances resized by :func:`~jaxcontact.control.patterns.stance_share` and the decoded animation's own feet
solved for that pattern, :mod:`jaxcontact.control.feet`).
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from typing import NamedTuple

import numpy as np

__all__ = ["StanceFit", "stance_fit", "save_stance_fit", "ground_speed", "STANCE_STEPS", "STANCE_CHECK_EVERY",
           "STANCE_STOP"]

STANCE_STEPS = 600  # the feet solve's most Adam steps for a stance share (chosen on 10 validation walks: at 200 the
# slowed walks kept 0.03-0.07 too much stance; experiments/results/control/speed-scaling-val-stance-fit*/)
STANCE_CHECK_EVERY = 20  # steps between judgements of the written animation's stance share
STANCE_STOP = 0.01  # stop once both legs' written stance shares are this near the asked one


class StanceFit(NamedTuple):
    """Stance share (both legs' mean fraction of frames in contact) = ``intercept`` + ``per_cm_s`` · mean ground
    speed (cm/s at 30 fps, the bundled models' skeleton), least squares over ``clips`` walks, with the rule
    (``eps_v`` cm² per frame, ``eps_h`` cm above rest) that labelled them."""

    intercept: float
    per_cm_s: float
    pearson_r: float
    residual_sd: float
    speed_range: tuple[float, float]
    eps_v: float
    eps_h: float
    clips: int
    note: str

    def share_at(self, speed) -> float:
        """The fitted stance share at ``speed`` cm/s."""
        return float(self.intercept + self.per_cm_s * float(speed))

    def covers(self, speed) -> bool:
        """Whether ``speed`` cm/s lies within the speeds of the walks the relation was fitted on."""
        return bool(self.speed_range[0] <= float(speed) <= self.speed_range[1])


def ground_speed(root_pos, fps: float = 30.0) -> float:
    """Mean ground speed (units per second) along a root path ``(F, 3)``: the ground distance over the duration."""
    p = np.asarray(root_pos, np.float64)[:, [0, 2]]
    if len(p) < 2:
        raise ValueError(f"ground_speed needs at least 2 frames, got {len(p)}")
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=-1)) / (len(p) - 1) * fps)


def save_stance_fit(fit: StanceFit, path) -> None:
    """``fit`` as JSON at ``path``, atomically."""
    from ..io.storage import atomic_write

    d = fit._asdict()
    d["speed_range"] = list(fit.speed_range)
    atomic_write(path, (json.dumps(d, indent=2) + "\n").encode())


@lru_cache(maxsize=4)
def stance_fit(path=None) -> StanceFit:
    """A relation saved by :func:`save_stance_fit`; by default the bundled one (``jaxcontact/data/stance_speed.json``,
    fitted by ``python experiments/speed_scaling.py --write-fit`` on the Bandai-Namco training walks, CC BY-NC 4.0
    data, labelled by the bundled rule)."""
    text = (resources.files("jaxcontact").joinpath("data/stance_speed.json").read_text() if path is None
            else open(path).read())
    d = json.loads(text)
    d["speed_range"] = tuple(float(x) for x in d["speed_range"])
    return StanceFit(**d)

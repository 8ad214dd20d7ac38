"""Visible style: how far a motion moved from its content towards a style, in posture and gait.

A classifier's accuracy (SA) says whether an output is *recognised* as the style; it does not say how much of
the style is there. This measure does, in the motion's own terms. Each clip is summarised by a descriptor of
its posture and gait, from the joint positions of its features (the root frame of the representation:
centimetres, the root projected to the floor, facing +Z):

* the mean position of each joint (posture: a stoop, a lowered hip, arms held in),
* its spread, the standard deviation over the clip (how far each limb swings),
* its mean speed relative to the root (how briskly the limbs move).

:func:`fit_axes` standardises each descriptor entry by the spread real takes of one style have around their
style's mean (pooled over styles) and takes, per style, the direction from the mean of the reference takes
(normal walks) to the mean of that style's takes; fit it on training and validation takes only.
:func:`shift` projects an output's change from its content on that direction, as a fraction of its length:
0 is the content unchanged, 1 as far as a real take of the style sits from a normal take on average. Its
calibration on held-out takes (a real take of the style against a normal take should read about 1, a normal
take against another about 0) is part of every report of it.

Everything here is numpy on arrays of features ``(F, J, 12)``; nothing depends on a model.
"""

from __future__ import annotations

import dataclasses
import json
from importlib import resources

import numpy as np

__all__ = ["descriptor", "StyleAxes", "fit_axes", "shift", "posture_distance", "frame_distance", "reach",
           "joint_distances", "save_axes", "load_axes", "FPS"]

FPS = 30.0  # the representation's frame rate


def _positions(features) -> np.ndarray:
    x = np.asarray(features, np.float64)
    if x.ndim != 3 or x.shape[-1] != 12:
        raise ValueError(f"features must be (F, J, 12), got {x.shape}")
    if x.shape[0] < 2:
        raise ValueError("a descriptor needs at least two frames")
    return x[..., 0:3]


def descriptor(features) -> np.ndarray:
    """The posture-and-gait descriptor of a clip, ``(7·J,)``: each joint's mean root-frame position (3·J,
    cm), its standard deviation over the clip (3·J, cm) and its mean speed relative to the root frame (J,
    cm/s at 30 fps)."""
    p = _positions(features)
    speed = np.linalg.norm(np.diff(p, axis=0), axis=-1).mean(0) * FPS
    return np.concatenate([p.mean(0).ravel(), p.std(0).ravel(), speed])


@dataclasses.dataclass(frozen=True)
class StyleAxes:
    """Per-style directions in descriptor space.

    Attributes:
        labels: the styles with a direction (the reference excluded).
        reference: the label the directions start from ("normal").
        means: each label's mean descriptor (the reference's too).
        scale: the pooled within-label standard deviation of each descriptor entry.
        counts: the takes each mean was made from.
    """

    labels: tuple
    reference: str
    means: dict
    scale: np.ndarray
    counts: dict

    def direction(self, label: str) -> np.ndarray:
        """The standardised direction from the reference's mean to ``label``'s."""
        if label not in self.means or label == self.reference:
            raise KeyError(f"no style direction for {label!r} (have {', '.join(self.labels)})")
        return (self.means[label] - self.means[self.reference]) / self.scale


def fit_axes(descriptors: dict, reference: str = "normal") -> StyleAxes:
    """Style directions from ``{label: [descriptor, ...]}`` (at least two takes of each label, the reference
    among them): each label's mean, and the entries standardised by the pooled within-label standard
    deviation (entries that never vary get scale 1)."""
    if reference not in descriptors:
        raise ValueError(f"the reference label {reference!r} has no takes")
    groups = {k: np.asarray(v, np.float64) for k, v in descriptors.items()}
    for k, g in groups.items():
        if g.ndim != 2 or len(g) < 2:
            raise ValueError(f"label {k!r}: need at least two descriptors, got {len(g)}")
    means = {k: g.mean(0) for k, g in groups.items()}
    resid = np.concatenate([g - means[k] for k, g in groups.items()])
    dof = sum(len(g) - 1 for g in groups.values())
    scale = np.sqrt((resid ** 2).sum(0) / dof)
    scale = np.where(scale > 1e-9, scale, 1.0)
    labels = tuple(sorted(k for k in groups if k != reference))
    return StyleAxes(labels, reference, means, scale, {k: len(g) for k, g in groups.items()})


def shift(axes: StyleAxes, label: str, output, content) -> float:
    """How far ``output`` (a descriptor) moved from ``content`` towards ``label``, as a fraction of the way
    from the reference's mean to the label's: ``(Δ·u) / (u·u)`` with Δ and u standardised."""
    u = axes.direction(label)
    d = (np.asarray(output, np.float64) - np.asarray(content, np.float64)) / axes.scale
    return float(d @ u / (u @ u))


def posture_distance(a, b) -> float:
    """Mean over joints of the distance (cm) between two clips' mean root-frame joint positions: defined for
    clips of any lengths (real takes against each other as well as an output against its content)."""
    pa, pb = _positions(a).mean(0), _positions(b).mean(0)
    if pa.shape != pb.shape:
        raise ValueError(f"different joint counts: {pa.shape[0]} and {pb.shape[0]}")
    return float(np.linalg.norm(pa - pb, axis=-1).mean())


def frame_distance(a, b) -> float:
    """Mean over frames and joints of the distance (cm) between two clips' root-frame joint positions, frame
    by frame (an output against its content: the same length)."""
    pa, pb = _positions(a), _positions(b)
    if pa.shape != pb.shape:
        raise ValueError(f"frame_distance needs clips of one shape, got {pa.shape} and {pb.shape}")
    return float(np.linalg.norm(pa - pb, axis=-1).mean())


def reach(features, joint: int) -> float:
    """How far a joint reaches out over a clip (cm): the largest distance of its root-frame position from its
    median position (a kicking foot's peak from where it stands, a punching hand's from where it is held)."""
    p = _positions(features)[:, joint]
    return float(np.linalg.norm(p - np.median(p, axis=0), axis=-1).max())


def joint_distances(a, b, joints) -> np.ndarray:
    """Each of ``joints``' mean distance (cm) between two clips of one length, frame by frame, in the root
    frame (relative to the hips, facing forward): how far an output's limbs sit from its content's."""
    pa, pb = _positions(a), _positions(b)
    if pa.shape != pb.shape:
        raise ValueError(f"joint_distances needs clips of one shape, got {pa.shape} and {pb.shape}")
    j = list(joints)
    return np.linalg.norm(pa[:, j] - pb[:, j], axis=-1).mean(0)


def save_axes(axes: StyleAxes, path, note: str = "") -> None:
    """``axes`` as JSON at ``path`` (atomically), with ``note`` saying what they were fitted on."""
    from ..io.storage import atomic_write

    d = {"descriptor": "per joint: mean root-frame position (3·J), its standard deviation (3·J), mean speed "
                       "relative to the root frame (J); cm, 30 fps", "note": note, "reference": axes.reference,
         "labels": list(axes.labels), "counts": axes.counts, "scale": axes.scale.tolist(),
         "means": {k: v.tolist() for k, v in axes.means.items()}}
    atomic_write(path, (json.dumps(d) + "\n").encode())


def load_axes(path=None) -> StyleAxes:
    """Style directions saved by :func:`save_axes`; by default the bundled ones
    (``jaxcontact/data/style_axes.json``: the Bandai-Namco dataset-2 walks of the training and validation takes,
    for the bundled models' 21-joint skeleton)."""
    text = (resources.files("jaxcontact").joinpath("data/style_axes.json").read_text() if path is None
            else open(path).read())
    d = json.loads(text)
    return StyleAxes(tuple(d["labels"]), d["reference"], {k: np.asarray(v) for k, v in d["means"].items()},
                     np.asarray(d["scale"]), dict(d["counts"]))

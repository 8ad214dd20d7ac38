"""The paper's evaluation metrics.

* :func:`contact_precision_recall`: Contact Precision-Recall (supplement §3.2). Events are touch-downs
  (0 → 1) and lift-offs (1 → 0); a predicted and a reference event match when they belong to the same
  leg and kind and lie less than ``tolerance + 1`` frames apart (|Δt| ≤ 1 at 30 fps, "less than 2
  frames"); matching is one-to-one, greedy by smallest |Δt|; counts are pooled over all clips.
* :func:`foot_skating`: Fv = mean of v_f · clamp(2 − 2^(h/H), 0, 1), H = 2.5 cm (after MANN).
* :func:`trajectory_error`: mean XZ distance (cm) and mean absolute heading difference (rad).
* :func:`route_distance` / :func:`time_lost`: how far a root path strays from another's route (the
  polyline, whatever the timing) and how much later it arrives along it.
* :func:`frechet_distance` / :func:`fmd_velocity`: Fréchet distance between Gaussians fitted to two sets
  of feature vectors (FMD on joint velocities).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = [
    "clip_foot_skating",
    "ContactCounts",
    "contact_events",
    "match_events",
    "contact_precision_recall",
    "event_offsets",
    "foot_skating",
    "foot_skating_by_contact",
    "trajectory_error",
    "route_distance",
    "time_lost",
    "frechet_distance",
    "fmd_velocity",
]


@dataclasses.dataclass(frozen=True)
class ContactCounts:
    """Event counts, pooled over clips by summing.

    ``precision`` = matched / predicted, and 0 when nothing was predicted (a model that predicts no
    contact change finds none of the events). ``recall`` = matched / reference, and undefined (NaN) when
    there was nothing to find: a clip without reference events adds nothing to the pooled recall's
    numerator or denominator (its predicted events still count against the pooled precision), and a pool
    without any reference event reports NaN rather than a made-up value."""

    matched: int
    predicted: int
    reference: int

    @property
    def precision(self) -> float:
        return self.matched / self.predicted if self.predicted else 0.0

    @property
    def recall(self) -> float:
        return self.matched / self.reference if self.reference else float("nan")

    @property
    def f1(self) -> float:
        """2·P·R / (P + R) (0 when both are 0; NaN when the recall is)."""
        return 2 * self.precision * self.recall / max(self.precision + self.recall, 1e-9)

    def __add__(self, other: "ContactCounts") -> "ContactCounts":
        return ContactCounts(self.matched + other.matched, self.predicted + other.predicted,
                             self.reference + other.reference)


def contact_events(contacts) -> list[tuple[int, int, int]]:
    """``(F, L)`` binary contacts → ``[(leg, kind, frame)]`` with kind +1 (touch-down: 0 → 1 at
    ``frame``) or −1 (lift-off)."""
    c = np.asarray(contacts).astype(np.int8)
    if c.ndim != 2:
        raise ValueError(f"contacts must be (frames, legs), got shape {c.shape}")
    d = np.diff(c, axis=0)
    f, leg = np.nonzero(d)
    return [(int(l), int(d[i, l]), int(i + 1)) for i, l in zip(f, leg)]


def match_events(pred, ref, tolerance: int = 1) -> int:
    """Number of one-to-one matches between event lists (same leg and kind, |Δt| ≤ tolerance), greedy by
    smallest |Δt| (ties by earlier frames)."""
    cands = []
    for i, (lp, kp, fp) in enumerate(pred):
        for j, (lr, kr, fr) in enumerate(ref):
            if lp == lr and kp == kr and abs(fp - fr) <= tolerance:
                cands.append((abs(fp - fr), fp, fr, i, j))
    cands.sort()
    used_p, used_r, n = set(), set(), 0
    for _, _, _, i, j in cands:
        if i not in used_p and j not in used_r:
            used_p.add(i)
            used_r.add(j)
            n += 1
    return n


def event_offsets(pred, ref, max_offset: int = 5) -> dict:
    """Where a prediction's contact events sit relative to the reference's: for every reference event, the
    signed frame offset (predicted − reference) of the nearest predicted event of the same leg and kind
    within ``max_offset`` frames (the earlier one on a tie). ``pred`` and ``ref`` are ``(F, L)`` binary
    contacts. Returns ``{"touch_down": offsets, "lift_off": offsets, "unmatched": count}`` (integer
    arrays); a stance that lengthens at both ends shows as negative touch-down and positive lift-off
    offsets."""
    ep, er = contact_events(pred), contact_events(ref)
    out = {1: [], -1: []}
    unmatched = 0
    for leg, kind, frame in er:
        cands = sorted((abs(f - frame), f - frame) for l, k, f in ep if l == leg and k == kind and abs(f - frame) <= max_offset)
        if cands:
            out[kind].append(cands[0][1])
        else:
            unmatched += 1
    return {"touch_down": np.asarray(out[1], int), "lift_off": np.asarray(out[-1], int), "unmatched": unmatched}


def contact_precision_recall(pred_clips, ref_clips, tolerance: int = 1) -> ContactCounts:
    """Pooled Contact Precision-Recall over clips. ``pred_clips`` and ``ref_clips`` are sequences of
    ``(F, 2)`` binary contact arrays of equal lengths, clip by clip (or ``(N, F, 2)`` arrays); two ``(F, 2)``
    arrays are one clip."""
    if getattr(pred_clips, "ndim", None) == 2 and getattr(ref_clips, "ndim", None) == 2:
        pred_clips, ref_clips = [pred_clips], [ref_clips]
    total = ContactCounts(0, 0, 0)
    if len(pred_clips) != len(ref_clips):
        raise ValueError(f"{len(pred_clips)} predicted clips but {len(ref_clips)} reference clips")
    for k, (p, r) in enumerate(zip(pred_clips, ref_clips)):
        if np.shape(p) != np.shape(r):
            raise ValueError(f"clip {k}: predicted contacts {np.shape(p)} but reference {np.shape(r)}")
        ep, er = contact_events(p), contact_events(r)
        total = total + ContactCounts(match_events(ep, er, tolerance), len(ep), len(er))
    return total


def foot_skating(positions, height_limit: float = 2.5) -> float:
    """Fv: ``positions (F, K, 3)`` of foot joints in cm with the floor at y = 0, 30 fps. Per frame the
    horizontal displacement v_f (cm per frame) is weighted by clamp(2 − 2^(h/H), 0, 1), h the mean height
    of the two frames; the mean over frames and joints."""
    p = _foot_positions(positions)
    if p.shape[0] < 2:
        return 0.0
    return float(np.mean(_weighted_steps(p, height_limit)))


def clip_foot_skating(clip, floor: float | None = None) -> float:
    """:func:`foot_skating` of a :class:`~jaxcontact.Clip`'s foot joints (cm per frame) on ``floor`` (cm; default
    the floor its own encoding found)."""
    feet = list(clip.joint_index().feet)
    floor = float(clip.encoded.floor) if floor is None else float(floor)
    return foot_skating(np.asarray(clip.positions)[:, feet] - np.array([0.0, floor, 0.0]))


def _foot_positions(positions) -> np.ndarray:
    """``positions`` as a float64 ``(F, K, 3)`` array, or a ValueError naming the shape it has."""
    p = np.asarray(positions, np.float64)
    if p.ndim != 3 or p.shape[-1] != 3:
        raise ValueError(f"positions must be (frames, joints, 3), got {p.shape}")
    return p


def _weighted_steps(p, height_limit):
    """Fv's terms ``(F − 1, K)``: each frame step's horizontal displacement of each joint, weighted by
    clamp(2 − 2^(h/H), 0, 1) with h the joint's mean height over the step's two frames."""
    v = np.linalg.norm(p[1:, :, [0, 2]] - p[:-1, :, [0, 2]], axis=-1)
    h = 0.5 * (p[1:, :, 1] + p[:-1, :, 1])
    return v * np.clip(2.0 - 2.0 ** (h / height_limit), 0.0, 1.0)


def foot_skating_by_contact(positions, contacts, legs, height_limit: float = 2.5) -> tuple[float, float]:
    """Fv of :func:`foot_skating` split by contact labels: ``positions (F, K, 3)`` of foot joints (cm, floor at
    y = 0, 30 fps), ``contacts (F, L)`` (0/1 or bool, per leg) and ``legs`` the leg index of each of the K
    joints → ``(on contact, in the air)``: the weighted displacement of each frame step summed where the
    joint's leg is in contact at both of its frames, and elsewhere, each over all frame steps and joints, so
    the two add up to Fv. The contacts may be another motion's (those a transfer was asked to keep)."""
    p = _foot_positions(positions)
    c = np.asarray(contacts).astype(bool)
    legs = np.asarray(legs, int)
    if c.ndim != 2 or c.shape[0] != p.shape[0]:
        raise ValueError(f"contacts must be (frames, legs) with the positions' {p.shape[0]} frames, got {c.shape}")
    if legs.shape != (p.shape[1],) or legs.min(initial=0) < 0 or legs.max(initial=0) >= c.shape[1]:
        raise ValueError(f"legs must give one of the {c.shape[1]} legs for each of the {p.shape[1]} joints, got {legs.tolist()}")
    if p.shape[0] < 2:
        return 0.0, 0.0
    wv = _weighted_steps(p, height_limit)
    st = c[:, legs]
    both = st[1:] & st[:-1]
    return float(np.mean(wv * both)), float(np.mean(wv * ~both))


def trajectory_error(pos_a, yaw_a, pos_b, yaw_b) -> tuple[float, float]:
    """Mean XZ distance (cm) and mean absolute heading difference (radians) between two root paths
    ``(F, 3)`` and headings ``(F,)``."""
    pa, pb = np.asarray(pos_a, np.float64), np.asarray(pos_b, np.float64)
    xz = float(np.mean(np.linalg.norm(pa[:, [0, 2]] - pb[:, [0, 2]], axis=-1)))
    d = np.angle(np.exp(1j * (np.asarray(yaw_a, np.float64) - np.asarray(yaw_b, np.float64))))
    return xz, float(np.mean(np.abs(d)))


def route_distance(pos, route) -> np.ndarray:
    """``(F,)`` ground distance (cm) of each root position ``pos (F, 3)`` from the route ``route (G, 3)``
    walks: the nearest point of its polyline in x, z, wherever along it and whenever."""
    p = np.asarray(pos, np.float64)[:, [0, 2]]
    r = np.asarray(route, np.float64)[:, [0, 2]]
    if len(r) == 1:
        return np.linalg.norm(p - r[0], axis=-1)
    a, d = r[:-1], np.diff(r, axis=0)  # segments a + t d, t in [0, 1]
    dd = np.maximum(np.sum(d * d, axis=-1), 1e-12)
    t = np.clip(np.einsum("fsk,sk->fs", p[:, None] - a[None], d) / dd, 0.0, 1.0)
    near = a[None] + t[..., None] * d[None]
    return np.min(np.linalg.norm(p[:, None] - near, axis=-1), axis=1)


def time_lost(pos, route, fps: float = 30.0) -> float:
    """Seconds by which a root path ``pos (F, 3)`` arrives later than ``route (F, 3)`` (the same clip
    length): the time the route took to cover the distance ``pos`` covers in all, subtracted from the
    clip's duration (0 when it goes as far; negative when it goes further)."""
    def arc(x):
        x = np.asarray(x, np.float64)[:, [0, 2]]
        return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(x, axis=0), axis=-1))])

    s_route, total = arc(route), arc(pos)[-1]
    t = np.arange(len(s_route)) / fps
    if total >= s_route[-1]:
        return float(-(total - s_route[-1]) / max(s_route[-1] / max(t[-1], 1e-9), 1e-9))
    return float(t[-1] - np.interp(total, s_route, t))


def _sqrtm_psd(a):
    w, v = np.linalg.eigh((a + a.T) / 2)
    return (v * np.sqrt(np.clip(w, 0, None))) @ v.T


def frechet_distance(x, y) -> float:
    """‖μx − μy‖² + tr(Σx + Σy − 2 (Σx Σy)^½) for feature sets ``(N, D)`` and ``(M, D)``."""
    x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
    for name, a in (("x", x), ("y", y)):
        if a.ndim != 2 or len(a) < 2:
            raise ValueError(f"frechet_distance: {name} must be (N, D) with N >= 2 (a covariance needs two samples), "
                             f"got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"frechet_distance: {name} has non-finite values")
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"frechet_distance: x has {x.shape[1]} features, y {y.shape[1]}")
    mx, my = x.mean(0), y.mean(0)
    cx, cy = np.atleast_2d(np.cov(x, rowvar=False)), np.atleast_2d(np.cov(y, rowvar=False))
    s = _sqrtm_psd(cx)
    cross = _sqrtm_psd(s @ cy @ s)  # (Σx^½ Σy Σx^½)^½ has the same trace as (Σx Σy)^½
    return float(np.sum((mx - my) ** 2) + np.trace(cx) + np.trace(cy) - 2 * np.trace(cross))


def fmd_velocity(vel_a, vel_b, std=None) -> float:
    """FMD on joint velocities: frames ``(N, J, 3)`` (root-frame velocities), each set flattened to 3·J
    per frame and divided by ``std`` (default: the pooled std of ``vel_b``, the data)."""
    a = np.asarray(vel_a, np.float64).reshape(len(vel_a), -1)
    b = np.asarray(vel_b, np.float64).reshape(len(vel_b), -1)
    if std is None:
        std = b.std(0) + 1e-8
    return frechet_distance(a / std, b / std)

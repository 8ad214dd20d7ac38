"""Contact patterns: per-leg 0/1 arrays ``(F, 2)`` at 30 fps (left first), as ``jaxcontact contacts --json``
prints them, and the edits of a clip's pattern: the paper's two (switching the leading leg, adding footsteps),
removing footsteps and shifting the timing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["check_pattern", "load_pattern", "switch_legs", "add_steps", "remove_steps", "shift_timing", "stance_share", "runs"]


def check_pattern(pattern, frames: int | None = None, source: str = "pattern") -> np.ndarray:
    """``pattern`` as a ``(F, 2)`` float32 array of 0/1, or a ``ValueError`` that says what is wrong."""
    p = np.asarray(pattern)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"{source}: a contact pattern is (frames, 2) (left, right), got shape {p.shape}")
    if frames is not None and len(p) != frames:
        beyond = ""
        if len(p) > frames:  # the first contact change past the clip's last frame, if any
            change = np.flatnonzero(np.any(np.diff(p[frames - 1 :], axis=0) != 0, axis=-1))
            if change.size:
                beyond = (f"; it has a contact event at frame {frames + int(change[0])}, beyond the clip's last frame "
                          f"{frames - 1}")
        raise ValueError(f"{source}: {len(p)} frames, but the clip has {frames} at 30 fps{beyond}")
    bad = ~np.isin(p, (0, 1))
    if bad.any():
        f, leg = np.argwhere(bad)[0]
        raise ValueError(f"{source}: values must be 0 or 1; frame {f}, {'left' if leg == 0 else 'right'} leg is {p[f, leg]!r}")
    return p.astype(np.float32)


def load_pattern(path, frames: int | None = None) -> np.ndarray:
    """A pattern from JSON with the keys of ``contacts --json`` (``fps`` 30, ``left``, ``right``)."""
    path = Path(path)
    try:
        d = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON ({e}); a contact pattern is JSON with 'left' and 'right' lists of "
                         "0 / 1 per frame at 30 fps, as `jaxcontact contacts --json` prints") from None
    if not isinstance(d, dict) or not {"left", "right"} <= set(d):
        raise ValueError(f"{path}: a contact pattern needs the keys 'left' and 'right' (as `jaxcontact contacts --json` prints)")
    fps = float(d.get("fps", 30.0))
    if abs(fps - 30.0) > 1e-6:
        raise ValueError(f"{path}: fps {fps:g}; patterns are at 30 fps, as the clip after resampling")
    if len(d["left"]) != len(d["right"]):
        raise ValueError(f"{path}: 'left' has {len(d['left'])} frames, 'right' {len(d['right'])}")
    return check_pattern(np.stack([np.asarray(d["left"]), np.asarray(d["right"])], axis=1), frames, str(path))


def runs(track) -> list[tuple[int, int, int]]:
    """The runs of one leg's 0/1 track: ``[(value, start, stop)]`` (stop exclusive)."""
    t = np.asarray(track).astype(int)
    edges = np.flatnonzero(np.diff(t)) + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [len(t)]])
    return [(int(t[a]), int(a), int(b)) for a, b in zip(starts, stops)]


def switch_legs(pattern) -> np.ndarray:
    """The leading leg switched: the left leg steps when the right one did, and the other way round."""
    p = check_pattern(pattern)
    return p[:, ::-1].copy()


def add_steps(pattern, n: int = 1, swing: int | None = None) -> np.ndarray:
    """``n`` more footsteps: each splits the longest stance (either leg; the earlier on ties) with a swing of
    ``swing`` frames in its middle. By default the swing is the clip's median swing, at most half the stance
    it splits and at least 4 frames (so a walk's stance of 16 frames gets an 8-frame swing, with 4 frames of
    stance either side)."""
    p = check_pattern(pattern).copy()
    if n < 1:
        raise ValueError(f"add_steps: n must be at least 1, got {n}")
    swings = [b - a for leg in range(2) for v, a, b in runs(p[:, leg]) if v == 0 and a > 0 and b < len(p)]
    median = int(np.median(swings)) if swings else 8
    for _ in range(n):
        stances = [(b - a, -a, leg, b) for leg in range(2) for v, a, b in runs(p[:, leg]) if v == 1]
        if not stances:
            raise ValueError("add_steps: the pattern has no stance to split")
        length, neg_a, leg, b = max(stances)
        a = -neg_a
        w = swing if swing is not None else max(4, min(median, length // 2))
        if length < w + 4:
            raise ValueError(f"add_steps: the longest stance ({length} frames) is too short for a {w}-frame swing")
        mid = (a + b) // 2
        p[mid - w // 2 : mid - w // 2 + w, leg] = 0.0
    return p


def remove_steps(pattern, n: int = 1) -> np.ndarray:
    """``n`` fewer footsteps: each fills a swing with stance, the foot staying planted across it (the swing
    of either leg that lies wholly inside the clip and nearest its middle; the earlier on ties). The other leg
    keeps its steps, so the walk has to slow down for the planted foot."""
    p = check_pattern(pattern).copy()
    if n < 1:
        raise ValueError(f"remove_steps: n must be at least 1, got {n}")
    F = len(p)
    for _ in range(n):
        swings = [(abs((a + b) / 2 - (F - 1) / 2), a, leg, b) for leg in range(2) for v, a, b in runs(p[:, leg])
                  if v == 0 and a > 0 and b < F]
        if not swings:
            raise ValueError("remove_steps: the pattern has no swing inside the clip to fill")
        _, a, leg, b = min(swings)
        p[a:b, leg] = 1.0
    return p


def pause_frames(base, target) -> np.ndarray:
    """``(F,)`` booleans: the frames of each run of the target's double support (both feet down) that holds
    half or more of a swing of the base (a step of either leg the base takes there, 3 frames or more; half,
    because labels may give the other foot a frame or two in the air at either end). A removed step
    (:func:`remove_steps`) plants both feet across a swing, which a walk cannot do while its hip keeps
    going; a shift, a leg switch or an added step leaves no swing of the base under both feet, and pauses
    nothing (nor does a stand, where the base has no swing)."""
    b, t = check_pattern(base), check_pattern(target, len(base))
    swings = [(a, c) for leg in range(b.shape[1]) for v, a, c in runs(b[:, leg]) if v == 0 and c - a >= 3]
    out = np.zeros(len(t), bool)
    for v, a, c in runs(t.min(axis=1)):
        if v == 1 and any(min(c, e) - max(a, s) >= 0.5 * (e - s) for s, e in swings):
            out[a:c] = True
    return out


def shift_timing(pattern, frames: int) -> np.ndarray:
    """The pattern ``frames`` frames later (earlier when negative), the first or last frame held at the end
    it leaves open."""
    p = check_pattern(pattern)
    idx = np.clip(np.arange(len(p)) - int(frames), 0, len(p) - 1)
    return p[idx].copy()


def stance_share(pattern, share: float, min_swing: int = 3, min_stance: int = 2) -> np.ndarray:
    """The pattern with each leg's stance share (its fraction of frames in contact) as near ``share`` as whole
    frames allow: every stance of the leg lengthened or shortened by one factor about its middle (a stance at
    either end of the clip keeps that end), each stance at least ``min_stance`` frames and each swing of at
    least ``min_swing`` frames keeping that many in its middle, so that the steps stay where they were and
    only their stance and swing lengths change. A leg that never or always touches is unchanged."""
    p = check_pattern(pattern)
    share = float(share)
    if not 0.0 < share < 1.0:
        raise ValueError(f"stance_share: share must be between 0 and 1, got {share!r}")
    F = len(p)
    out = p.copy()
    for leg in range(p.shape[1]):
        rs = runs(p[:, leg])
        if len(rs) == 1:
            continue

        def build(r: float) -> np.ndarray:
            t = np.zeros(F, np.float32)
            for v, a, b in rs:
                if v != 1:
                    continue
                n = max(min_stance, int(round((b - a) * r)))
                if a == 0:
                    t[:n] = 1.0
                elif b == F:
                    t[max(F - n, 0) :] = 1.0
                else:
                    s = int(np.floor((a + b) / 2 - n / 2 + 0.5))
                    t[max(s, 0) : max(s + n, 0)] = 1.0
            for v, a, b in rs:  # each swing inside the clip keeps its middle frames
                if v == 0 and a > 0 and b < F and b - a >= min_swing:
                    c = (a + b) // 2 - min_swing // 2
                    t[c : c + min_swing] = 0.0
            return t

        # one factor for all the leg's stances: the nearest share on a fine grid, ties to the factor nearest 1
        grid = np.linspace(0.05, 4.0, 791)
        cands = [build(r) for r in grid]
        errs = np.array([abs(float(t.mean()) - share) for t in cands])
        best = np.flatnonzero(errs <= errs.min() + 1e-12)
        out[:, leg] = cands[int(best[np.argmin(np.abs(grid[best] - 1.0))])]
    return out

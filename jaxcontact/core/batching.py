"""Padding frames to a few shared lengths, and cutting long clips into overlapping windows.

Jitted functions compile once per input shape. Clips come in every length, so the representation pads
them to a *bucket* size (:func:`bucket_size`, by repeating the last frame) and cuts the result back;
models trained on fixed-length windows process a long clip as half-overlapping windows whose outputs
are cross-faded (:func:`window_starts`, :func:`crossfade`).
"""

from __future__ import annotations

import jax
import numpy as np

__all__ = ["bucket_size", "pad_frames", "bucketed", "window_starts", "crossfade_ramp", "crossfade"]


def bucket_size(n: int, minimum: int = 64) -> int:
    """The padded frame count used for ``n`` frames: the next power of two (at least ``minimum``), then
    multiples of 4096, so that clips of many lengths share a few compiled shapes."""
    if n <= 4096:
        return max(minimum, 1 << max(n - 1, 1).bit_length())
    return -(-n // 4096) * 4096


def pad_frames(x, size: int, axis: int = 0):
    """Pad ``x`` (numpy) along ``axis`` to ``size`` by repeating its last frame."""
    x = np.asarray(x)
    n = x.shape[axis]
    if n >= size:
        return x
    last = np.take(x, [n - 1], axis=axis)
    reps = [1] * x.ndim
    reps[axis] = size - n
    return np.concatenate([x, np.tile(last, reps)], axis=axis)


def bucketed(fn, *arrays):
    """Call a per-frame function ``fn(*arrays)`` (frames on axis 0) on copies padded to
    :func:`bucket_size` and cut the outputs back, returning numpy arrays."""
    n = np.shape(arrays[0])[0]
    size = bucket_size(n)
    out = fn(*(pad_frames(a, size) for a in arrays))
    return jax.tree_util.tree_map(lambda o: np.asarray(o)[:n], out)


def window_starts(frames: int, window: int) -> list[int]:
    """First frames of half-overlapping ``window``-frame windows covering ``frames`` frames (the last one
    ends at the last frame; one window starting at 0 when the clip is not longer than a window)."""
    if frames <= window:
        return [0]
    starts = list(range(0, frames - window + 1, window // 2))
    if starts[-1] != frames - window:
        starts.append(frames - window)
    return starts


def crossfade_ramp(window: int) -> np.ndarray:
    """The weight of each frame of a window in a cross-fade: a triangle, 1 at both ends, largest in the middle."""
    return np.minimum(np.arange(1, window + 1), np.arange(window, 0, -1)).astype(np.float32)


def crossfade(frames: int, window: int, pieces, axis: int = -2):
    """Blend overlapping windows ``[(start, x)]`` (``x`` with ``window`` frames on ``axis``) into one array
    of ``frames`` frames: each window is weighted by a triangular ramp (1 at its ends, largest in the middle),
    so every frame is a convex mix of the windows covering it."""
    ramp = crossfade_ramp(window)
    acc, wsum = None, np.zeros(frames, np.float32)
    for s, x in pieces:
        x = np.moveaxis(np.asarray(x, np.float32), axis, -1)
        n = min(window, frames - s)
        if acc is None:
            acc = np.zeros(x.shape[:-1] + (frames,), np.float32)
        acc[..., s : s + n] += x[..., :n] * ramp[:n]
        wsum[s : s + n] += ramp[:n]
    return np.moveaxis(acc / wsum, -1, axis)

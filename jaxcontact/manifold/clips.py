"""Whole clips of any length through a manifold trained on fixed-length windows: half-overlapping
windows of the training length, cross-faded (:func:`jaxcontact.core.batching.crossfade`). Each window
function is jitted once at import and compiles once per model and window shape."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..core.batching import crossfade, pad_frames, window_starts
from .model import ManifoldModel, decode, per_joint, project

__all__ = ["decoded_motion", "project_clip", "sample_clip"]


@jax.jit
def _project_window(model, x, h):
    return project(model, x[None], h[None])[0]


@jax.jit
def _decode_window(model, z, h):
    """``n`` latents ``z (n, ...)`` with one hip window ``h (T, 3)``."""
    return decode(model, z, jnp.broadcast_to(h[None], (z.shape[0],) + h.shape))


def _padded(a, frames, window):
    return pad_frames(np.asarray(a), max(frames, window), axis=0)


def _flat_frames(model: ManifoldModel, features) -> np.ndarray:
    """``(F, 12·J)`` from either layout, in numpy (no per-length device work)."""
    f = np.asarray(features)
    J = model.num_joints
    if f.ndim == 3 and f.shape[1:] == (J, 12):
        return f.reshape(len(f), 12 * J)
    if f.ndim == 2 and f.shape[1] == 12 * J:
        return f
    raise ValueError(f"clip features must be (F, {12 * J}) or (F, {J}, 12), got {f.shape}")


def project_clip(model: ManifoldModel, features, hip) -> np.ndarray:
    """Project a clip of any length onto the manifold: features ``(F, 12·J)`` or ``(F, J, 12)`` and hip
    ``(F, 3)`` → ``(F, 12·J)``."""
    F = np.shape(hip)[0]
    if np.shape(features)[0] != F:
        raise ValueError(f"the clip has {np.shape(features)[0]} frames of features but {F} of hip signal")
    T = model.window
    f = _padded(_flat_frames(model, features), F, T)
    h = _padded(hip, F, T)
    pieces = [(s, _project_window(model, f[s : s + T], h[s : s + T])) for s in window_starts(F, T)]
    return crossfade(F, T, pieces, axis=-2)


def sample_clip(model: ManifoldModel, hip, n: int, rng) -> np.ndarray:
    """``n`` motions ``(n, F, 12·J)`` following a hip trajectory ``(F, 3)`` of any length; each sample
    keeps one latent along the clip (for the frame-level variant a per-frame latent is drawn for the
    whole clip)."""
    F = np.shape(hip)[0]
    T = model.window
    h = _padded(hip, F, T)
    frame_level = model.config.variant == "frame"
    z = jax.random.normal(rng, (n,) + model.latent_shape(len(h) if frame_level else T))
    pieces = []
    for s in window_starts(F, T):
        zz = z[:, s : s + T] if frame_level else z
        pieces.append((s, _decode_window(model, zz, h[s : s + T])))
    return crossfade(F, T, pieces, axis=-2)


def decoded_motion(model: ManifoldModel, clip, features, hip=None, rules=None):
    """Decoded features ``(F, 12·J)`` of ``clip`` (along ``hip``, default the clip's own) reconstructed as a
    :class:`jaxcontact.Motion` from the clip's first root position and heading, in its world frame and units,
    by ``rules`` (an :class:`~jaxcontact.InferenceRules`; None: the model's own)."""
    from ..representation.clip import decode_clip
    from ..representation.features import Encoded

    enc = clip.encoded
    h = enc.hip if hip is None else np.asarray(hip)
    e = Encoded(np.asarray(per_joint(model, features)), h, enc.root_pos, enc.root_yaw, enc.floor)
    return decode_clip(clip, model.rules if rules is None else rules, e)

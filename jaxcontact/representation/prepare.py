"""Bringing a motion to the working convention: the profile's root as the skeleton root, centimetres,
30 frames per second."""

from __future__ import annotations

import math
from functools import partial

import jax
import numpy as np

from ..core import rotations as rot
from ..core.batching import bucketed
from ..core.motion import POSITION_CHANNELS, Motion
from ..core.profiles import SkeletonProfile
from ..core.skeleton import Skeleton, global_to_local

__all__ = ["FPS", "prepare", "resample", "onto_skeleton"]

FPS = 30.0


def resample(motion: Motion, fps: float = FPS) -> Motion:
    """Resample to ``fps``: an integer ratio keeps every k-th frame (60 → 30, 120 → 30); other rates
    interpolate rotations by slerp and translations linearly."""
    src = motion.fps
    ratio = src / fps
    if abs(ratio - round(ratio)) < 1e-3 and round(ratio) >= 1:
        k = int(round(ratio))
        return motion.replace(rotations=motion.rotations[::k], translations=motion.translations[::k],
                              frame_time=1.0 / fps)
    n = int(math.floor(motion.duration * fps + 1e-9)) + 1
    s = np.arange(n) * (src / fps)
    i0 = np.minimum(np.floor(s).astype(int), motion.num_frames - 1)
    i1 = np.minimum(i0 + 1, motion.num_frames - 1)
    a = (s - i0)[:, None]
    with jax.enable_x64(True):
        q = np.asarray(rot.slerp(motion.rotations[i0], motion.rotations[i1], np.broadcast_to(a, i0.shape + (motion.num_joints,))))
    t = motion.translations[i0] * (1 - a[..., None]) + motion.translations[i1] * a[..., None]
    return motion.replace(rotations=q, translations=t, frame_time=1.0 / fps)


def prepare(motion: Motion, profile: SkeletonProfile, fps: float = FPS, joints=None) -> Motion:
    """Bring a motion to the working convention: the profile's root joint becomes the skeleton root
    (static joints above it are folded into it), lengths in centimetres, ``fps`` frames per second.
    ``joints`` optionally keeps only the named joints (their global transforms are kept exactly; the
    skeleton offsets become each joint's median local translation)."""
    skel = motion.skeleton
    keep_names = list(joints) if joints is not None else None
    root = skel.index(profile.root)
    below = _descendants(skel, root)
    if keep_names is None:
        keep = below
    else:
        missing = [n for n in keep_names if n not in skel.names]
        if missing:
            raise ValueError(f"joints {missing} not in the skeleton")
        keep = sorted(skel.index(n) for n in keep_names)
        if root not in keep:
            raise ValueError(f"the joint subset must contain the root {profile.root!r}")
        if any(j not in below for j in keep):
            raise ValueError("the joint subset must lie below the root")
    with jax.enable_x64(True):
        gq, gp = motion.global_transforms()
        sub = skel.subset(keep)
        lq, lt = bucketed(partial(global_to_local, sub.parents), gq[:, keep], gp[:, keep])
    s = profile.scale
    lt = lt * s
    offsets = np.median(lt, axis=0)
    offsets[0] = np.asarray(skel.offsets)[root] * s
    # a joint keeps animated translations when it had position channels or, after dropping joints
    # above it, its local translation varies; it then gets position channels so nothing is lost
    varies = np.abs(lt - offsets[None]).max(axis=(0, 2)) > 1e-6 * max(1.0, float(np.abs(offsets).max()))
    has_pos = [any(c in POSITION_CHANNELS for c in motion.channels[j]) or k == 0 or bool(varies[k])
               for k, j in enumerate(keep)]
    trans = np.where(np.asarray(has_pos)[None, :, None], lt, offsets[None])
    channels = []
    for k, j in enumerate(keep):
        ch = motion.channels[j]
        if has_pos[k] and not any(c in POSITION_CHANNELS for c in ch):
            ch = POSITION_CHANNELS + ch
        channels.append(ch)
    ends = tuple((j, tuple(float(v) * s for v in off)) for j, off in sub.end_sites)
    out = Motion(
        Skeleton(sub.names, sub.parents, offsets, ends), lq, trans, motion.frame_time, tuple(channels)
    )
    return resample(out, fps)


def _descendants(skel: Skeleton, j: int) -> list[int]:
    out = {j}
    for i, p in enumerate(skel.parents):
        if p in out:
            out.add(i)
    return sorted(out)


def onto_skeleton(original: Motion, decoded: Motion) -> Motion:
    """Put a motion decoded on the prepared skeleton (the profile's root at index 0, the input's units)
    back onto the ``original`` file's full skeleton: the joints :func:`prepare` dropped above the root
    (such as Bandai-Namco's static ``joint_Root``) keep their own animation, resampled to the decoded
    rate (their last frame held if the decoded motion is longer), and the root's local transform is
    re-expressed relative to its original parent so that its global placement is the decoded one.
    Channels are the original file's (position channels are added to the root if it had none)."""
    so, sd = original.skeleton, decoded.skeleton
    if tuple(so.names) == tuple(sd.names):
        return decoded
    missing = [n for n in sd.names if n not in so.names]
    if missing:
        raise ValueError(f"the decoded motion's joints {missing} are not in the original skeleton")
    orig = resample(original, decoded.fps)
    F = decoded.num_frames
    idx = np.minimum(np.arange(F), orig.num_frames - 1)
    rots = np.array(orig.rotations[idx], np.float64)
    trans = np.array(orig.translations[idx], np.float64)
    ix = [so.index(n) for n in sd.names]
    rots[:, ix] = decoded.rotations
    trans[:, ix] = decoded.translations
    root = ix[0]
    parent = so.parents[root]
    if parent >= 0:
        with jax.enable_x64(True):
            gq, gp = orig.replace(rotations=rots, translations=trans).global_transforms()
        qp = np.asarray(gq[:, parent], np.float64)
        inv = qp * np.array([1.0, -1.0, -1.0, -1.0])
        rots[:, root] = rot.np_mul(inv, np.asarray(decoded.rotations[:, 0], np.float64))
        trans[:, root] = rot.np_rotate(inv, np.asarray(decoded.translations[:, 0], np.float64) - np.asarray(gp[:, parent]))
    channels = list(original.channels)
    if not any(c in POSITION_CHANNELS for c in channels[root]):
        channels[root] = POSITION_CHANNELS + channels[root]
    return Motion(so, rots, trans, decoded.frame_time, tuple(channels))

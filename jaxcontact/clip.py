"""One motion through the whole representation: prepare → encode → contact labels → decode."""

from __future__ import annotations

import dataclasses

import numpy as np

from . import bodyparts
from .bvh import Motion
from .contacts import EPS_H, EPS_V, foot_contacts
from .features import Encoded, encode, joint_index, prepare
from .skeleton import bucket_size, pad_frames
from .profiles import SkeletonProfile, detect_profile, get_profile
from .reconstruct import reconstruct

__all__ = ["Clip", "encode_motion", "decode_clip", "resolve_profile"]


@dataclasses.dataclass(frozen=True)
class Clip:
    """A prepared motion with its representation and contact labels (numpy arrays, 30 fps, cm).

    Attributes:
        motion: the prepared motion (profile root at index 0, cm, 30 fps).
        profile: the skeleton profile.
        encoded: the representation (features, hip, root path, floor).
        contacts: ``(F, 2)`` per-leg labels, left first.
        positions: ``(F, J, 3)`` global joint positions in cm (floor not shifted).
    """

    motion: Motion
    profile: SkeletonProfile
    encoded: Encoded
    contacts: np.ndarray
    positions: np.ndarray

    @property
    def num_frames(self) -> int:
        return self.motion.num_frames

    def main_children(self):
        return bodyparts.main_children(self.motion.skeleton, bodyparts.body_graph(self.motion.skeleton, self.profile))


def resolve_profile(motion: Motion, dataset: str | None = None, source: str = "motion") -> SkeletonProfile:
    return get_profile(dataset) if dataset else detect_profile(motion.skeleton, source)


def encode_motion(motion: Motion, profile: SkeletonProfile | str | None = None, joints=None,
                  eps_v: float = EPS_V, eps_h: float = EPS_H) -> Clip:
    """Prepare, encode and label a motion (the profile is detected from the joint names if omitted)."""
    if profile is None or isinstance(profile, str):
        profile = resolve_profile(motion, profile)
    pm = prepare(motion, profile, joints=joints)
    idx = joint_index(pm.skeleton, profile)
    gq, gp = pm.global_transforms()
    F = pm.num_frames
    size = bucket_size(F)  # padded (with a valid length) so clips of many lengths share compiled code
    enc = encode(pad_frames(gq, size), pad_frames(gp, size), idx, length=F)
    shifted = pad_frames(gp, size) - np.array([0.0, 1.0, 0.0], np.float32) * np.asarray(enc.floor)
    contacts = np.asarray(foot_contacts(shifted, idx.feet, eps_v, eps_h, length=F))[:F]
    feats, hip, root_pos, root_yaw, floor = (np.asarray(a) for a in enc)
    enc = Encoded(feats[:F], hip[:F], root_pos[:F], root_yaw[:F], floor)
    return Clip(pm, profile, enc, contacts, np.asarray(gp))


def decode_clip(clip: Clip, mode: str = "velocity", encoded: Encoded | None = None, drift_gain: float = 0.0) -> Motion:
    """Back to a :class:`Motion` in the input's world frame and units (optionally from other
    features/hip of the same length, e.g. a model's output; ``drift_gain`` for the velocity mode, see
    :func:`jaxcontact.reconstruct.decode`)."""
    enc = clip.encoded if encoded is None else encoded
    return reconstruct(enc, clip.motion, clip.profile.scale, clip.main_children(), mode, drift_gain)

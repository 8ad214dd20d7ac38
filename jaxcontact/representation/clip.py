"""One motion through the whole representation: prepare → encode → contact labels → decode."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..core import bodyparts
from ..core.batching import bucket_size, pad_frames
from ..core.motion import Motion
from ..core.rules import InferenceRules
from ..core.profiles import SkeletonProfile, detect_profile, get_profile
from .contacts import EPS_H, EPS_V, foot_contacts
from .features import Encoded, JointIndex, encode, joint_index
from .prepare import prepare
from .reconstruct import reconstruct

__all__ = ["Clip", "encode_motion", "encode_labelled", "decode_clip", "resolve_profile"]


@dataclasses.dataclass(frozen=True)
class Clip:
    """A prepared motion with its representation and contact labels (numpy arrays, 30 fps, cm).

    Attributes:
        motion: the prepared motion (profile root at index 0, cm, 30 fps).
        profile: the skeleton profile.
        encoded: the representation (``features (F, J, 12)``, ``hip (F, 3)``, root path, floor).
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

    @property
    def features(self) -> np.ndarray:
        """``(F, J, 12)`` the 12·J representation."""
        return self.encoded.features

    @property
    def hip(self) -> np.ndarray:
        """``(F, 3)`` the hip signal (v_x, v_z, ω_y)."""
        return self.encoded.hip

    def joint_index(self) -> JointIndex:
        return joint_index(self.motion.skeleton, self.profile)

    def main_children(self):
        return bodyparts.main_children(self.motion.skeleton, bodyparts.body_graph(self.motion.skeleton, self.profile))


def resolve_profile(motion: Motion, dataset: str | None = None, source: str = "motion") -> SkeletonProfile:
    """The named profile, or the one detected from the joint names."""
    return get_profile(dataset) if dataset else detect_profile(motion.skeleton, source)


def encode_labelled(global_rotations, global_positions, idx: JointIndex, length, eps_v: float = EPS_V,
                    eps_h: float = EPS_H):
    """Encode end-padded clips and label their contacts on the floor-shifted positions.

    ``global_rotations (..., F, J, 4)``, ``global_positions (..., F, J, 3)`` (cm, 30 fps) and the valid
    frame counts ``length (...)`` → ``(Encoded, contacts (..., F, 2))`` as numpy arrays."""
    gp = np.asarray(global_positions)
    enc = encode(global_rotations, gp, idx, length=length)
    floor = np.asarray(enc.floor)
    shifted = gp - floor[..., None, None, None] * np.array([0.0, 1.0, 0.0], np.float32)
    contacts = np.asarray(foot_contacts(shifted, idx.feet, eps_v, eps_h, length=length))
    return Encoded(*(np.asarray(a) for a in enc)), contacts


def encode_motion(motion: Motion, profile: SkeletonProfile | str | None = None, joints=None,
                  eps_v: float = EPS_V, eps_h: float = EPS_H, source: str = "motion") -> Clip:
    """Prepare, encode and label a motion (the profile is detected from the joint names if omitted).

    Returns a :class:`Clip` with ``clip.features (F, J, 12)``, ``clip.hip (F, 3)`` and
    ``clip.contacts (F, 2)`` at 30 fps. ``source`` (a file name) is named in errors."""
    if profile is None or isinstance(profile, str):
        profile = resolve_profile(motion, profile, source)
    missing = profile.missing(motion.skeleton)
    if missing:
        names = motion.skeleton.names
        raise ValueError(f"{source}: its skeleton ({len(names)} joints: {', '.join(names[:6])}"
                         f"{', ...' if len(names) > 6 else ''}) is not a {profile.name} skeleton; it lacks {missing}")
    bad = motion.non_finite()
    if bad:
        raise ValueError(f"{source}: {bad}")
    pm = prepare(motion, profile, joints=joints)
    idx = joint_index(pm.skeleton, profile)
    gq, gp = pm.global_transforms()
    F = pm.num_frames
    size = bucket_size(F)  # padded (with a valid length) so clips of many lengths share compiled code
    enc, contacts = encode_labelled(pad_frames(gq, size), pad_frames(gp, size), idx, F, eps_v, eps_h)
    feats, hip, root_pos, root_yaw, floor = enc
    enc = Encoded(feats[:F], hip[:F], root_pos[:F], root_yaw[:F], floor)
    return Clip(pm, profile, enc, contacts[:F], np.asarray(gp))


def decode_clip(clip: Clip, rules: InferenceRules = InferenceRules(), encoded: Encoded | None = None) -> Motion:
    """Back to a :class:`Motion` in the input's world frame and units (optionally from other
    features/hip of the same length, e.g. a model's output), by ``rules``' reconstruction
    (default the paper's; see :func:`jaxcontact.representation.reconstruct.decode`)."""
    enc = clip.encoded if encoded is None else encoded
    return reconstruct(enc, clip.motion, clip.profile.scale, clip.main_children(), rules)

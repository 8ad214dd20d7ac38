"""The paper's motion representation: preparing motions (root, cm, 30 fps), the 12·J features and the
hip signal, contact labels (supplement Eq. 2), the three reconstruction modes, foot locking (an IK post-process), and whole clips."""

from .clip import Clip, decode_clip, encode_labelled, encode_motion, resolve_profile
from .contacts import EPS_H, EPS_V, PAPER_EPS_H, PAPER_EPS_V, feature_contacts, foot_contacts
from .features import (Encoded, JointIndex, encode, facing_yaw, floor_height, gaussian_smooth, hip_signal,
                       integrate_hip, joint_index, joint_velocities, next_diff, soft_min, wrap_angle)
from .footlock import leg_chains, lock_feet, lock_motion
from .prepare import FPS, prepare, resample
from .reconstruct import MODES, correct_bone_lengths, decode, reconstruct

__all__ = [
    "Clip", "EPS_H", "EPS_V", "Encoded", "FPS", "JointIndex", "MODES", "PAPER_EPS_H", "PAPER_EPS_V",
    "correct_bone_lengths", "decode", "decode_clip", "encode", "encode_labelled", "encode_motion", "facing_yaw",
    "feature_contacts", "floor_height", "foot_contacts", "gaussian_smooth", "hip_signal", "integrate_hip",
    "joint_index", "joint_velocities", "leg_chains", "lock_feet", "lock_motion", "next_diff", "prepare", "reconstruct", "resample", "resolve_profile",
    "soft_min", "wrap_angle",
]

"""The foundation: quaternion math, skeletons and forward kinematics, the :class:`Motion` container,
per-skeleton profiles, the body-part graph, and padding clips to shared shapes."""

from . import rotations
from .batching import bucket_size, bucketed, crossfade, pad_frames, window_starts
from .bodyparts import BodyGraph, body_graph, main_children
from .motion import POSITION_CHANNELS, ROTATION_CHANNELS, Motion, default_channels
from .profiles import MOTION_PUZZLE_CMU_JOINTS, PROFILES, SkeletonProfile, detect_profile, get_profile
from .skeleton import Skeleton, forward_kinematics, forward_kinematics_loop, global_to_local, tree_levels

__all__ = [
    "BodyGraph", "MOTION_PUZZLE_CMU_JOINTS", "Motion", "POSITION_CHANNELS", "PROFILES", "ROTATION_CHANNELS",
    "Skeleton", "SkeletonProfile", "body_graph", "bucket_size", "bucketed", "crossfade", "default_channels",
    "detect_profile", "forward_kinematics", "forward_kinematics_loop", "get_profile", "global_to_local",
    "main_children", "pad_frames", "rotations", "tree_levels", "window_starts",
]

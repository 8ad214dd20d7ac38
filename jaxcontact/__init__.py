"""jaxcontact: decoupled contact for fine-grained motion style transfer, in JAX."""

from . import rotations
from .bvh import BvhError, Motion, default_channels, load_bvh, parse_bvh, save_bvh
from .skeleton import Skeleton, forward_kinematics, forward_kinematics_loop, global_to_local

__version__ = "0.1.0"

__all__ = [
    "BvhError",
    "Motion",
    "Skeleton",
    "default_channels",
    "forward_kinematics",
    "forward_kinematics_loop",
    "global_to_local",
    "load_bvh",
    "parse_bvh",
    "rotations",
    "save_bvh",
]

"""Files in and out: BVH reading and writing, atomic writes, and model/skeleton storage."""

from .bvh import BvhError, format_bvh, load_bvh, parse_bvh, save_bvh
from .storage import (atomic_write, bundle_metadata, load_bundle, save_bundle, skeleton_from_json, skeleton_to_json,
                      write_json_atomic)

__all__ = ["BvhError", "atomic_write", "bundle_metadata", "format_bvh", "load_bundle", "load_bvh", "parse_bvh",
           "save_bundle", "save_bvh", "skeleton_from_json", "skeleton_to_json", "write_json_atomic"]

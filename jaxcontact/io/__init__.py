"""Files in and out: BVH reading and writing, atomic writes, and model/skeleton storage."""

from .bvh import BvhError, format_bvh, load_bvh, parse_bvh, save_bvh
from .bundles import describe_model, read_model, write_model
from .storage import (atomic_write, bundle_metadata, skeleton_from_json, skeleton_to_json,
                      write_json_atomic)

__all__ = ["BvhError", "atomic_write", "bundle_metadata", "describe_model", "format_bvh", "load_bvh", "parse_bvh",
           "read_model", "save_bvh", "skeleton_from_json", "skeleton_to_json", "write_json_atomic", "write_model"]

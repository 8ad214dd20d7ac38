"""The ``jaxcontact`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .bvh import BvhError, load_bvh


def _motion_info(path: str) -> dict:
    m = load_bvh(path)
    joints = [
        {
            "name": name,
            "parent": m.skeleton.names[p] if p >= 0 else None,
            "channels": list(m.channels[j]),
            "rotation_order": m.rotation_order(j) or None,
            "offset": [float(v) for v in m.skeleton.offsets[j]],
        }
        for j, (name, p) in enumerate(zip(m.skeleton.names, m.skeleton.parents))
    ]
    return {
        "file": str(path),
        "frames": m.num_frames,
        "fps": m.fps,
        "frame_time": m.frame_time,
        "duration": m.duration,
        "joints": joints,
        "end_sites": len(m.skeleton.end_sites),
    }


def cmd_info(args) -> int:
    info = _motion_info(args.file)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"{info['file']}")
    print(f"  frames    {info['frames']}")
    print(f"  fps       {info['fps']:.3f}  (frame time {info['frame_time']:g} s)")
    print(f"  duration  {info['duration']:.3f} s")
    print(f"  joints    {len(info['joints'])} (+{info['end_sites']} end sites)")
    width = max(len(j["name"]) for j in info["joints"])
    for j in info["joints"]:
        parent = j["parent"] or "-"
        print(f"    {j['name']:<{width}}  parent {parent:<{width}}  {' '.join(j['channels'])}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="jaxcontact", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("info", help="describe a BVH file (joints, channels, frames, fps)")
    s.add_argument("file", help="a .bvh or .bvh.gz file")
    s.add_argument("--json", action="store_true", help="print JSON (keys: frames, fps, joints, ...)")
    s.set_defaults(func=cmd_info)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (BvhError, FileNotFoundError) as e:
        print(f"jaxcontact: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())

"""The ``jaxcontact`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .bvh import BvhError, load_bvh
from .profiles import PROFILES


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


def _load_clip(args):
    from .clip import encode_motion

    m = load_bvh(args.file)
    return encode_motion(m, getattr(args, "dataset", None))


def cmd_contacts(args) -> int:
    clip = _load_clip(args)
    c = clip.contacts.astype(int)
    if args.plot:
        from .plots import plot_hip_contacts

        plot_hip_contacts(args.plot, clip.encoded.hip, c, title=Path(args.file).name)
    if args.json:
        print(json.dumps({"fps": 30.0, "left": c[:, 0].tolist(), "right": c[:, 1].tolist()}))
        return 0
    print(f"{args.file}: {clip.num_frames} frames at 30 fps ({clip.profile.name} skeleton)")
    for leg, name in enumerate(("left", "right")):
        line = "".join("#" if v else "." for v in c[:, leg])
        print(f"  {name:<5} stance {c[:, leg].mean():.2f}  {line}")
    if args.plot:
        print(f"  plot written to {args.plot}")
    return 0


def cmd_reconstruct(args) -> int:
    from .bvh import save_bvh
    from .clip import decode_clip

    clip = _load_clip(args)
    out = decode_clip(clip, args.mode)
    save_bvh(args.output, out)
    ref = clip.positions
    got = out.global_positions() * clip.profile.scale
    err = np.linalg.norm(got - ref, axis=-1)
    print(f"{args.output}: {out.num_frames} frames, {args.mode}-based; joint position error "
          f"mean {err.mean():.4f} cm, max {err.max():.4f} cm")
    return 0


class _Progress:
    """A tqdm bar per stage, fed by the library's ``progress(stage, done, total)`` callback."""

    def __init__(self, enabled=True):
        self.enabled = enabled and sys.stderr.isatty() or enabled == "always"
        self.bar, self.stage = None, None

    def __call__(self, stage, done, total):
        if not self.enabled:
            return
        from tqdm import tqdm

        if stage != self.stage:
            self.close()
            self.bar, self.stage = tqdm(total=total, desc=stage, unit="clip", file=sys.stderr), stage
        self.bar.n = done
        self.bar.refresh()

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def cmd_dataset(args) -> int:
    from . import datasets

    cfg = datasets.DatasetConfig(window=args.window, stride=args.stride, seed=args.seed,
                                 joints="motion_puzzle" if args.motion_puzzle_joints else None)
    prog = _Progress(not args.json)
    try:
        ds = datasets.build_dataset(args.data, cfg, dataset=args.dataset, progress=prog)
    finally:
        prog.close()
    summary = {
        "clips": ds.num_clips, "held_out_clips": int(ds.test.sum()), "frames": int(len(ds.features)),
        "windows": int(len(ds.windows)), "train_windows": int(len(ds.window_ids("train"))),
        "test_windows": int(len(ds.window_ids("test"))), "joints": len(ds.skeleton.names),
        "profile": ds.profile, "skipped_short_clips": len(ds.skipped),
        "stance_fraction": float(np.asarray(ds.contacts).mean()),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        for k, v in summary.items():
            print(f"  {k:<20} {v}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="jaxcontact", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("info", help="describe a BVH file (joints, channels, frames, fps)")
    s.add_argument("file", help="a .bvh or .bvh.gz file")
    s.add_argument("--json", action="store_true", help="print JSON (keys: frames, fps, joints, ...)")
    s.set_defaults(func=cmd_info)

    s = sub.add_parser("contacts", help="per-leg foot contacts at 30 fps (supplement Eq. 2)")
    s.add_argument("file", help="a .bvh or .bvh.gz file")
    s.add_argument("--dataset", choices=sorted(PROFILES), help="skeleton profile (default: detected)")
    s.add_argument("--json", action="store_true", help="print JSON with keys fps, left, right")
    s.add_argument("--plot", metavar="OUT.png", help="write the hip velocity with the contact intervals")
    s.set_defaults(func=cmd_contacts)

    s = sub.add_parser("reconstruct", help="encode into the representation and decode back")
    s.add_argument("file", help="a .bvh or .bvh.gz file")
    s.add_argument("--mode", choices=("rotation", "position", "velocity"), default="velocity")
    s.add_argument("--dataset", choices=sorted(PROFILES), help="skeleton profile (default: detected)")
    s.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    s.set_defaults(func=cmd_reconstruct)

    s = sub.add_parser("dataset", help="build (or load from the cache) the windowed training data")
    s.add_argument("--data", nargs="+", required=True, help="folders or BVH files")
    s.add_argument("--dataset", choices=("bandai", "100style", "xia"), help="force an adapter (default: by file name)")
    s.add_argument("--window", type=int, default=64)
    s.add_argument("--stride", type=int, default=32)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--motion-puzzle-joints", action="store_true", help="CMU: keep Motion Puzzle's 21 joints")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_dataset)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (BvhError, FileNotFoundError, ValueError) as e:
        print(f"jaxcontact: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())

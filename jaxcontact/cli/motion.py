"""Commands on one motion file: ``info``, ``contacts`` and ``reconstruct`` (``info`` also describes a model
file or workdir). Labels and representations only: none of these imports Optax or Orbax (``contacts
--predict`` loads f_δ on demand)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..io.bvh import load_bvh
from . import UsageError, check_output

__all__ = ["cmd_info", "cmd_contacts", "cmd_reconstruct", "cmd_render", "load_clip", "motion_info"]


def motion_info(path: str) -> dict:
    """Joints, parents, channels, frames and timing of a BVH file, as printed by ``info --json``."""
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


def cmd_model_info(path: Path, as_json: bool) -> int:
    """``info`` on a model file or training workdir: what it holds, without loading its weights."""
    from ..io.bundles import describe_model

    d = describe_model(path)
    if as_json:
        print(json.dumps(d, indent=2, allow_nan=False))
        return 0
    print(f"{d['path']}: {d['description']} ({d['kind']}; metadata version {d['version']}, {d['dtype']} parameters)")
    print("  configuration  " + ", ".join(f"{k}={v}" for k, v in d["model_config"].items()))
    if d["arrays"]:
        print("  statistics     " + ", ".join(f"{k} {tuple(v)}" for k, v in d["arrays"].items()))
    for k, v in d["settings"].items():
        print(f"  {k:<14} {json.dumps(v) if isinstance(v, (dict, list)) else v}")
    card = d["info"]
    for k in ("licence", "license", "trained_on", "command", "step", "workdir"):
        if k in card:
            print(f"  {k:<14} {card[k]}")
    return 0


def cmd_info(args) -> int:
    path = Path(args.file)
    if path.suffix == ".msgpack" or path.is_dir():
        return cmd_model_info(path, args.json)
    info = motion_info(args.file)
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


def load_clip(path, dataset=None):
    """A BVH file through the representation (profile ``dataset`` or detected)."""
    from ..representation.clip import encode_motion

    return encode_motion(load_bvh(path), dataset, source=str(path))


def cmd_contacts(args) -> int:
    clip = load_clip(args.file, args.dataset)
    c = clip.contacts.astype(int)
    if args.predict:
        from ..fdelta.evaluate import predict_states
        from ..fdelta.model import load

        c = predict_states(load(args.checkpoint), clip.hip).astype(int)
    if args.plot:
        from ..render.plots import plot_hip_contacts

        plot_hip_contacts(args.plot, clip.hip, c, title=Path(args.file).name)
    if args.json:
        print(json.dumps({"fps": 30.0, "left": c[:, 0].tolist(), "right": c[:, 1].tolist()}))
        return 0
    source = "predicted by f_δ from the hip velocity" if args.predict else "labelled (supplement Eq. 2)"
    print(f"{args.file}: {clip.num_frames} frames at 30 fps ({clip.profile.name} skeleton), contacts {source}")
    for leg, name in enumerate(("left", "right")):
        line = "".join("#" if v else "." for v in c[:, leg])
        print(f"  {name:<5} stance {c[:, leg].mean():.2f}  {line}")
    if args.plot:
        print(f"  plot written to {args.plot}")
    return 0


def cmd_lock_feet(args) -> int:
    """Foot locking by IK on a BVH file's own contacts (or f_δ's), written at 30 fps on its own skeleton."""
    from ..io.bvh import save_bvh
    from ..metrics import foot_skating
    from ..representation.footlock import lock_profile_motion
    from ..representation.prepare import resample
    from .progress import print_result

    if args.half_life < 0 or args.leash <= 0:
        raise UsageError(f"--half-life must be >= 0 and --leash positive, got {args.half_life:g} and {args.leash:g}")
    check_output(args.output)
    original = load_bvh(args.file)
    clip = load_clip(args.file, args.dataset)
    held = clip.contacts
    if args.predict:
        from ..fdelta.evaluate import predict_states
        from ..fdelta.model import load

        held = predict_states(load(args.checkpoint), clip.hip)
    motion = resample(original, 30.0)  # the clip's frames, on the file's whole skeleton and in its units
    if motion.num_frames != clip.num_frames:
        raise RuntimeError(f"{args.file}: {motion.num_frames} frames at 30 fps against the clip's {clip.num_frames}")
    feet = clip.profile.foot_indices(motion.skeleton)
    locked = lock_profile_motion(motion, clip.profile, held, half_life=args.half_life, radius_cm=args.leash)
    save_bvh(args.output, locked)
    floor = np.array([0.0, float(clip.encoded.floor), 0.0])
    fv = lambda m: foot_skating(m.global_positions()[:, list(feet)] * clip.profile.scale - floor)  # noqa: E731
    report = {"output": str(args.output), "frames": locked.num_frames, "fps": 30.0,
              "contacts": "predicted by f_δ" if args.predict else "labels",
              "left_stance": float(np.mean(held[:, 0])), "right_stance": float(np.mean(held[:, 1])),
              "foot_skating_before": fv(motion), "foot_skating_after": fv(locked)}
    print_result(report, args.json, width=20)
    return 0


def cmd_render(args) -> int:
    from ..render.animation import figure_of_clip, render_animation, render_strip

    out = Path(args.output)
    kind = out.suffix.lower()
    if kind not in (".gif", ".png", ".mp4"):
        raise UsageError(f"-o {out}: write a .gif, .mp4 (animations) or .png (film strip)")
    check_output(out)
    if args.every is not None and args.every < 1:
        raise UsageError(f"--every must be at least 1, got {args.every}")
    if args.fps <= 0:
        raise UsageError(f"--fps must be positive, got {args.fps}")
    if args.contacts_from and len(args.contacts_from) != len(args.files):
        raise UsageError(f"--contacts-from: {len(args.contacts_from)} patterns for {len(args.files)} files")
    clips = [load_clip(f, args.dataset) for f in args.files]
    if args.contacts_from:
        from ..control.patterns import load_pattern

        patterns = [load_pattern(p, frames=c.num_frames) for p, c in zip(args.contacts_from, clips)]
    elif args.contacts == "predicted":
        from ..fdelta.evaluate import predict_states
        from ..fdelta.model import load

        f = load(args.checkpoint)
        patterns = [predict_states(f, c.hip) for c in clips]
    else:
        patterns = [c.contacts for c in clips]
    figs = [figure_of_clip(c, p, Path(name).name.split(".")[0]) for c, p, name in zip(clips, patterns, args.files)]
    if kind == ".png":
        render_strip(out, figs, every=args.every, spread=args.spread)
    else:
        render_animation(out, figs, fps=args.fps, every=args.every or 1)
    print(f"{out}: {len(figs)} motion{'s' if len(figs) > 1 else ''}, feet coloured by "
          f"{'the given patterns' if args.contacts_from else 'f_δ' if args.contacts == 'predicted' else 'contact labels'}")
    return 0


def cmd_reconstruct(args) -> int:
    from ..io.bvh import save_bvh
    from ..core.rules import InferenceRules
    from ..representation.clip import decode_clip, encode_motion
    from ..representation.prepare import onto_skeleton

    check_output(args.output)
    original = load_bvh(args.file)
    clip = encode_motion(original, args.dataset, source=str(args.file))
    out = decode_clip(clip, InferenceRules(mode=args.mode))
    save_bvh(args.output, onto_skeleton(original, out))  # the file's whole skeleton (a static root above the profile's too)
    ref = clip.positions
    got = out.global_positions() * clip.profile.scale
    err = np.linalg.norm(got - ref, axis=-1)
    print(f"{args.output}: {out.num_frames} frames, {args.mode}-based; joint position error "
          f"mean {err.mean():.4f} cm, max {err.max():.4f} cm")
    return 0

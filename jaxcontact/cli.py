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
    if args.predict:
        from .contact_model import load_contact_model

        model = load_contact_model(args.checkpoint)
        c = model.contacts(clip.encoded.hip).astype(int)
    if args.plot:
        from .plots import plot_hip_contacts

        plot_hip_contacts(args.plot, clip.encoded.hip, c, title=Path(args.file).name)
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
    ds = _build_dataset(args, cfg, quiet=args.json)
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


def _saved_data_config(checkpoint):
    """The dataset configuration a training workdir was built with (defaults otherwise)."""
    from . import datasets

    if checkpoint and Path(checkpoint).is_dir():
        saved = json.loads((Path(checkpoint) / "config.json").read_text()).get("data_config")
        if saved:
            return datasets.DatasetConfig(**saved)
    return datasets.DatasetConfig()


def _build_dataset(args, cfg, quiet=False):
    from . import datasets

    prog = _Progress(not quiet)
    try:
        return datasets.build_dataset(args.data, cfg, dataset=args.dataset, progress=prog)
    finally:
        prog.close()


class _StepReporter:
    """A tqdm bar over training steps on a terminal, plain lines otherwise."""

    def __init__(self, total, desc, keys):
        self.keys = keys
        self.bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=desc, unit="step", file=sys.stderr)

    def __call__(self, step, m):
        vals = {k: f"{m[k]:.4f}" for k in self.keys if k in m}
        if self.bar is not None:
            self.bar.n = step
            self.bar.set_postfix(vals)
            self.bar.refresh()
        else:
            print(f"step {step}  " + "  ".join(f"{k} {v}" for k, v in vals.items()), flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _run_training(args, train_fn, cfg, desc, keys) -> int:
    """Build the dataset, then ``train_fn(ds, workdir, cfg, ...)`` with a step reporter."""
    ds = _build_dataset(args, cfg.data)
    report = _StepReporter(cfg.train.steps, desc, keys)
    try:
        train_fn(ds, args.workdir, cfg, resume=args.resume, callback=report,
                 data_args={"data": [str(d) for d in args.data], "dataset": args.dataset})
    finally:
        report.close()
    print(f"checkpoints and metrics in {args.workdir}")
    return 0


def cmd_train_contact(args) -> int:
    import dataclasses

    from . import train
    from .contact_model import ContactTrainConfig, train_contact

    train.maybe_initialize_distributed(args.distributed)
    cfg = ContactTrainConfig()
    tc = dataclasses.replace(cfg.train, steps=args.steps, batch_size=args.batch_size, learning_rate=args.lr,
                             seed=args.seed, checkpoint_every=args.checkpoint_every)
    cfg = dataclasses.replace(cfg, train=tc)
    return _run_training(args, train_contact, cfg, "train f_δ", ("loss", "frame_accuracy"))


def cmd_eval_contact(args) -> int:
    from .contact_model import clip_arrays, evaluate_contact, load_contact_model

    model = load_contact_model(args.checkpoint)
    ds = _build_dataset(args, _saved_data_config(args.checkpoint), quiet=args.json)
    result = evaluate_contact(model, clip_arrays(ds, args.split), seed=args.seed)
    result["split"] = args.split
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{result['clips']} clips ({args.split}), {result['events']} reference events")
        print(f"  precision {result['precision']:.4f}  recall {result['recall']:.4f}")
        print(f"  with hip x U[0.5, 1.5]: precision {result['scaled_precision']:.4f}  recall {result['scaled_recall']:.4f}")
    return 0


def cmd_train_manifold(args) -> int:
    import dataclasses

    from . import train
    from .manifold_model import PRESETS, train_manifold

    train.maybe_initialize_distributed(args.distributed)
    cfg = PRESETS[args.config]
    cfg = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, variant=args.variant))
    overrides = {k: v for k, v in (("steps", args.steps), ("lr_schedule", args.lr_schedule),
                                   ("final_lr_fraction", args.final_lr_fraction)) if v is not None}
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, **overrides))
    return _run_training(args, train_manifold, cfg, f"train manifold ({args.variant})", ("loss", "reconstruction", "kl", "velocity_drift", "foot_contact"))


def cmd_eval_manifold(args) -> int:
    from .manifold_model import evaluate_manifold

    model, gain = _manifold_and_gain(args)
    ds = _build_dataset(args, _saved_data_config(args.checkpoint), quiet=args.json)
    res = evaluate_manifold(model, ds, split=args.split, samples=args.samples, mode=args.mode, drift_gain=gain)
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"  {k:<30} {v}")
    return 0


def _manifold_and_gain(args):
    """The manifold of ``--checkpoint`` and the drift gain to reconstruct with (``--drift-gain``, checked
    before anything loads, else the model's own)."""
    from .manifold_model import load_manifold

    if args.drift_gain is not None and not 0.0 <= args.drift_gain <= 1.0:
        raise ValueError(f"--drift-gain must be in [0, 1], got {args.drift_gain}")
    model = load_manifold(args.checkpoint)
    return model, (model.drift_gain if args.drift_gain is None else args.drift_gain)


def _manifold_inputs(path, model):
    from .clip import encode_motion

    clip = encode_motion(load_bvh(path), model.profile)
    if clip.motion.skeleton.names != model.skeleton.names:
        raise ValueError(f"{path}: its skeleton ({clip.profile.name}, {len(clip.motion.skeleton.names)} joints) "
                         f"is not the manifold's ({model.profile}, {len(model.skeleton.names)} joints)")
    return clip


def _write_decoded(clip, features, path, mode, drift_gain=0.0):
    from .bvh import save_bvh
    from .clip import decode_clip
    from .features import Encoded

    enc = clip.encoded
    e = Encoded(np.asarray(features), enc.hip, enc.root_pos, enc.root_yaw, enc.floor)
    save_bvh(path, decode_clip(clip, mode, e, drift_gain))


def cmd_sample(args) -> int:
    import jax

    model, gain = _manifold_and_gain(args)
    clip = _manifold_inputs(args.hip_from, model)
    out = Path(args.out)
    samples = model.sample_clip(clip.encoded.hip, args.n, jax.random.PRNGKey(args.seed))
    stem = Path(args.hip_from).name.split(".")[0]
    for k in range(args.n):
        _write_decoded(clip, samples[k], out / f"{stem}_sample{k:02d}.bvh", args.mode, gain)
    print(f"{args.n} motions following the hip of {args.hip_from} written to {out}")
    return 0


def cmd_project(args) -> int:
    model, gain = _manifold_and_gain(args)
    clip = _manifold_inputs(args.file, model)
    feats = model.project_clip(clip.encoded.features, clip.encoded.hip)
    _write_decoded(clip, feats, args.output, args.mode, gain)
    print(f"{args.output}: {args.file} projected onto the manifold ({args.mode}-based reconstruction)")
    return 0


DRIFT_HELP = ("velocity mode: pull each integrated step towards the predicted positions by K in [0, 1] "
              "(default: the manifold's own setting; 0 is the paper's rule)")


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
    s.add_argument("--predict", action="store_true", help="contacts predicted by f_δ from the hip velocity")
    s.add_argument("--checkpoint", help="f_δ training workdir or .msgpack (default: the bundled model)")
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

    s = sub.add_parser("train-contact", help="train f_δ (hip velocity → contacts)")
    s.add_argument("--data", nargs="+", required=True, help="folders or BVH files")
    s.add_argument("--dataset", choices=("bandai", "100style", "xia"), help="force an adapter (default: detected)")
    s.add_argument("--workdir", required=True, help="checkpoints, config.json and metrics.jsonl go here")
    s.add_argument("--steps", type=int, default=20000)
    s.add_argument("--batch-size", type=int, default=256)
    s.add_argument("--lr", type=float, default=1e-4)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--checkpoint-every", type=int, default=1000)
    s.add_argument("--resume", action="store_true", help="continue from the latest checkpoint in --workdir")
    s.add_argument("--distributed", action="store_true", help="call jax.distributed.initialize() (multi-host)")
    s.set_defaults(func=cmd_train_contact)

    s = sub.add_parser("eval-contact", help="Contact Precision-Recall of f_δ against the labels")
    s.add_argument("--checkpoint", help="training workdir or .msgpack (default: the bundled model)")
    s.add_argument("--data", nargs="+", required=True, help="folders or BVH files")
    s.add_argument("--dataset", choices=("bandai", "100style", "xia"))
    s.add_argument("--split", choices=("all", "train", "test"), default="all",
                   help="evaluate every clip (default) or one part of the builder's split")
    s.add_argument("--seed", type=int, default=0, help="seed of the random hip scaling")
    s.add_argument("--json", action="store_true", help="keys: precision, recall, scaled_precision, scaled_recall, clips, events")
    s.set_defaults(func=cmd_eval_contact)

    from .manifold_model import PRESETS

    s = sub.add_parser("train-manifold", help="train the CVAE motion manifold")
    s.add_argument("--data", nargs="+", required=True)
    s.add_argument("--dataset", choices=("bandai", "100style", "xia"))
    s.add_argument("--config", choices=sorted(PRESETS), default="cpu")
    s.add_argument("--variant", choices=("sequence", "frame", "nohip"), default="sequence")
    s.add_argument("--workdir", required=True)
    s.add_argument("--steps", type=int)
    s.add_argument("--lr-schedule", choices=("constant", "cosine"), help="default: the config's")
    s.add_argument("--final-lr-fraction", type=float, help="cosine: the last step's learning rate / the peak")
    s.add_argument("--resume", action="store_true")
    s.add_argument("--distributed", action="store_true")
    s.set_defaults(func=cmd_train_manifold)

    s = sub.add_parser("eval-manifold", help="sample from the manifold along held-out hips and score it")
    s.add_argument("--checkpoint", help="training workdir or .msgpack (default: the bundled manifold)")
    s.add_argument("--data", nargs="+", required=True)
    s.add_argument("--dataset", choices=("bandai", "100style", "xia"))
    s.add_argument("--split", choices=("all", "train", "test"), default="all")
    s.add_argument("--samples", type=int, default=20)
    s.add_argument("--mode", choices=("rotation", "position", "velocity"), default="velocity")
    s.add_argument("--drift-gain", type=float, metavar="K", help=DRIFT_HELP)
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_eval_manifold)

    s = sub.add_parser("sample", help="N motions that follow the hip of FILE")
    s.add_argument("--hip-from", required=True, metavar="FILE")
    s.add_argument("-n", type=int, default=5)
    s.add_argument("--out", required=True, metavar="DIR")
    s.add_argument("--checkpoint", help="training workdir or .msgpack (default: the bundled manifold)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--mode", choices=("rotation", "position", "velocity"), default="velocity")
    s.add_argument("--drift-gain", type=float, metavar="K", help=DRIFT_HELP)
    s.set_defaults(func=cmd_sample)

    s = sub.add_parser("project", help="project a motion onto the manifold (clean-up)")
    s.add_argument("file")
    s.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    s.add_argument("--checkpoint", help="training workdir or .msgpack (default: the bundled manifold)")
    s.add_argument("--mode", choices=("rotation", "position", "velocity"), default="velocity")
    s.add_argument("--drift-gain", type=float, metavar="K", help=DRIFT_HELP)
    s.set_defaults(func=cmd_project)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (BvhError, FileNotFoundError, FileExistsError, ValueError, FloatingPointError) as e:
        print(f"jaxcontact: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())

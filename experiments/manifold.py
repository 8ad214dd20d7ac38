"""Train a CVAE manifold variant on the Bandai-Namco training split and evaluate it on the held-out takes.

    python experiments/manifold.py --variant sequence [--config cpu] [--steps N] [--resume]
    python experiments/manifold.py --variant frame
    python experiments/manifold.py --variant nohip

Workdir: runs/manifold_<variant> (resumable; checkpoints every 500 steps). Writes
experiments/results/manifold_<variant>.json (held-out metrics, velocity-based reconstruction, 20 samples
per hip trajectory), copies the training metrics to experiments/results/manifold_<variant>_metrics.jsonl,
and with --export writes the bundled default manifold (jaxcontact/data/models/manifold_bandai.msgpack).
Models trained on Bandai-Namco data are CC BY-NC 4.0.
"""

import argparse
import dataclasses
import json
import shutil
import sys
import time
from pathlib import Path

from jaxcontact import datasets as D
from jaxcontact.manifold_model import DEFAULT_MANIFOLD, PRESETS, evaluate_manifold, load_manifold, train_manifold

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", choices=("sequence", "frame", "nohip"), default="sequence")
    ap.add_argument("--config", choices=sorted(PRESETS), default="cpu")
    ap.add_argument("--steps", type=int)
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--eval-only", action="store_true", help="evaluate the workdir's latest checkpoint again")
    ap.add_argument("--export", action="store_true", help="write the bundled default manifold")
    args = ap.parse_args()
    mocap = D.mocap_dir()
    data = [mocap / "bandai-namco-1", mocap / "bandai-namco-2"]
    if not all(d.is_dir() for d in data):
        sys.exit(f"shared motion capture not found at {mocap} (set JAXCONTACT_MOCAP)")
    cfg = PRESETS[args.config]
    cfg = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, variant=args.variant))
    if args.steps:
        cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, steps=args.steps))
    workdir = ROOT / "runs" / f"manifold_{args.variant}"
    ds = D.build_dataset(data, cfg.data)
    t0 = time.time()

    def report(step, m):
        print(f"step {step:6d}  loss {m['loss']:.4f}  rec {m['reconstruction']:.4f}  kl {m['kl']:.3f}  "
              f"|g| {m['grad_norm']:.3f}  {time.time() - t0:7.1f} s", flush=True)

    if not args.eval_only:
        train_manifold(ds, workdir, cfg, resume=args.resume, callback=report,
                       data_args={"data": ["bandai-namco-1", "bandai-namco-2"]})
    train_s = time.time() - t0
    model = load_manifold(workdir)
    t1 = time.time()
    res = evaluate_manifold(model, ds, split="test", samples=args.samples)
    res["eval_seconds"] = round(time.time() - t1, 1)
    out = {
        "command": f"python experiments/manifold.py --variant {args.variant} --config {args.config}"
                   + (f" --steps {args.steps}" if args.steps else "") + (" --resume" if args.resume else ""),
        "variant": args.variant, "config": args.config, "train_seconds_this_run": round(train_s, 1),
        "steps": cfg.train.steps, "held_out": res,
        "train_config": dataclasses.asdict(cfg.train), "model_config": dataclasses.asdict(cfg.model),
        "random_offsets": cfg.random_offsets,
    }
    results = ROOT / "experiments" / "results"
    results.mkdir(parents=True, exist_ok=True)
    path = results / f"manifold_{args.variant}.json"
    if args.eval_only and path.exists():  # re-evaluating keeps the record of how the model was trained
        before = json.loads(path.read_text())
        out.update({k: before[k] for k in ("command", "train_seconds_this_run", "steps") if k in before})
        out["re_evaluated_by"] = "python experiments/manifold.py --eval-only"
    path.write_text(json.dumps(out, indent=2))
    shutil.copy(workdir / "metrics.jsonl", results / f"manifold_{args.variant}_metrics.jsonl")
    if args.export:
        model = dataclasses.replace(model, info={"trained_on": "Bandai-Namco 1+2 training split",
                                                 "licence": "CC BY-NC 4.0 (trained on Bandai-Namco data)",
                                                 "command": out["command"], "held_out": res})
        DEFAULT_MANIFOLD.parent.mkdir(parents=True, exist_ok=True)
        model.save(DEFAULT_MANIFOLD)
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()

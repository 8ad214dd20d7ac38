"""Train f_δ (hip velocity → contacts) on the Bandai-Namco training split and evaluate it on the
held-out takes; export the bundled default model.

    python experiments/fdelta.py [--workdir runs/fdelta_bandai] [--steps 20000] [--resume]

Resumable (checkpoints every 1000 steps in the workdir). Writes experiments/results/fdelta_bandai.json
(held-out Contact Precision-Recall, plain and with random hip scaling in [0.5, 1.5]), copies the
training metrics to experiments/results/fdelta_bandai_metrics.jsonl and exports the model to
jaxcontact/data/models/fdelta_bandai.msgpack (+ .json). Bandai-Namco data is CC BY-NC 4.0, and so is
the exported model.
"""

import argparse
import dataclasses
import json
import shutil
import sys
import time
from pathlib import Path

from jaxcontact import datasets as D
from jaxcontact.contact_model import DEFAULT_MODEL, ContactTrainConfig, clip_arrays, evaluate_contact, train_contact

ROOT = Path(__file__).resolve().parents[1]
PAPER = {"STYLE100": {"precision": 0.8229, "recall": 0.8754, "scaled_precision": 0.7676, "scaled_recall": 0.8455},
         "CMU": {"precision": 0.7182, "recall": 0.7083, "scaled_precision": 0.6188, "scaled_recall": 0.7005}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workdir", default=str(ROOT / "runs" / "fdelta_bandai"))
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--resume", action="store_true")
    args = ap.parse_args()
    mocap = D.mocap_dir()
    data = [mocap / "bandai-namco-1", mocap / "bandai-namco-2"]
    if not all(d.is_dir() for d in data):
        sys.exit(f"shared motion capture not found at {mocap} (set JAXCONTACT_MOCAP)")
    cfg = ContactTrainConfig()
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, steps=args.steps))
    ds = D.build_dataset(data, cfg.data)
    t0 = time.time()

    def report(step, m):
        print(f"step {step:6d}  loss {m['loss']:.4f}  frame acc {m['frame_accuracy']:.4f}  "
              f"|g| {m['grad_norm']:.3f}  {time.time() - t0:7.1f} s", flush=True)

    model = train_contact(ds, args.workdir, cfg, resume=args.resume, callback=report,
                          data_args={"data": ["bandai-namco-1", "bandai-namco-2"]})
    train_s = time.time() - t0
    test = evaluate_contact(model, clip_arrays(ds, "test"))
    train = evaluate_contact(model, clip_arrays(ds, "train"))
    result = {
        "command": "python experiments/fdelta.py --steps %d" % args.steps,
        "data": "Bandai-Namco datasets 1 + 2; split by take, stratified by (style, content), seed 0",
        "train_clips": int((ds.test == 0).sum()), "test_clips": int(ds.test.sum()),
        "train_windows": int(len(ds.window_ids("train"))), "steps": args.steps,
        "train_seconds_this_run": round(train_s, 1),
        "held_out": test, "training_split": train, "paper_table_1": PAPER,
        "config": {"train": dataclasses.asdict(cfg.train), "model": dataclasses.asdict(cfg.model),
                   "data": dataclasses.asdict(cfg.data), "scale_range": cfg.scale_range, "scale_prob": cfg.scale_prob},
    }
    out = ROOT / "experiments" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "fdelta_bandai.json").write_text(json.dumps(result, indent=2))
    shutil.copy(Path(args.workdir) / "metrics.jsonl", out / "fdelta_bandai_metrics.jsonl")
    model = dataclasses.replace(model, info={"profile": ds.profile, "trained_on": "Bandai-Namco 1+2 training split",
                                             "licence": "CC BY-NC 4.0 (trained on Bandai-Namco data)",
                                             "held_out": {k: test[k] for k in ("precision", "recall", "scaled_precision", "scaled_recall")},
                                             "command": result["command"]})
    DEFAULT_MODEL.parent.mkdir(parents=True, exist_ok=True)
    model.save(DEFAULT_MODEL)
    print(json.dumps({k: test[k] for k in ("precision", "recall", "scaled_precision", "scaled_recall", "clips", "events")}, indent=2))


if __name__ == "__main__":
    main()

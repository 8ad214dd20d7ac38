"""Train f_δ (hip velocity → contacts) on the Bandai-Namco training split with the ``paper`` configuration
and evaluate it on the held-out takes.

    python experiments/fdelta.py [--run paper-bandai] [--steps 20000] [--resume]
    python experiments/fdelta.py --run gait-labels --eps-v 12 --eps-h 3   # the labels of experiments/gait_shares.py

Resumable (checkpoints every 1000 steps in runs/fdelta/<run>). Writes experiments/results/fdelta/<run>/:
result.json (held-out Contact Precision-Recall, plain and with random hip scaling in [0.5, 1.5]),
metrics.jsonl (the training metrics), run.json (for the index) and card.json, the model card the
release is exported with:

    jaxcontact export fdelta --checkpoint runs/fdelta/<run> --card experiments/results/fdelta/<run>/card.json \
        -o jaxcontact/data/models/fdelta_bandai.msgpack

Bandai-Namco data is CC BY-NC 4.0, and so is the exported model.
"""

import argparse
import dataclasses
import json
import shutil
import time

from common import LICENCE, TRAINED_ON, bandai_folders, record_run, run_dir, workdir as run_workdir, write_json

from jaxcontact import datasets as D
from jaxcontact.fdelta import CONFIGS, clip_arrays, evaluate_contact, train_contact
PAPER = {"STYLE100": {"precision": 0.8229, "recall": 0.8754, "scaled_precision": 0.7676, "scaled_recall": 0.8455},
         "CMU": {"precision": 0.7182, "recall": 0.7083, "scaled_precision": 0.6188, "scaled_recall": 0.7005}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", default="paper-bandai", help="the run's name: runs/fdelta/<run>, experiments/results/fdelta/<run>/")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--eps-v", type=float, help="the contact rule's ε_v (cm² per 30 fps frame; default: the bundled rule's)")
    ap.add_argument("--eps-h", type=float, help="the contact rule's ε_H (cm above rest; default: the bundled rule's)")
    args = ap.parse_args()
    data = bandai_folders()
    workdir = run_workdir("fdelta", args.run)
    cfg = CONFIGS["paper"]
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, steps=args.steps))
    rule = {k: v for k, v in (("eps_v", args.eps_v), ("eps_h", args.eps_h)) if v is not None}
    if rule:
        cfg = dataclasses.replace(cfg, data=dataclasses.replace(cfg.data, **rule))
    ds = D.build_dataset(data, cfg.data)
    t0 = time.time()

    def report(step, m):
        print(f"step {step:6d}  loss {m['loss']:.4f}  frame acc {m['frame_accuracy']:.4f}  "
              f"|g| {m['grad_norm']:.3f}  {time.time() - t0:7.1f} s", flush=True)

    model = train_contact(ds, workdir, cfg, resume=args.resume, callback=report,
                          data_args={"data": ["bandai-namco-1", "bandai-namco-2"]})
    train_s = time.time() - t0
    test = evaluate_contact(model, clip_arrays(ds, "test"))
    train = evaluate_contact(model, clip_arrays(ds, "train"))
    result = {
        "command": f"python experiments/fdelta.py --run {args.run} --steps {args.steps}"
                   + "".join(f" --{k.replace('_', '-')} {v:g}" for k, v in rule.items()),
        "contact_rule": {"eps_v": cfg.data.eps_v, "eps_h": cfg.data.eps_h},
        "data": "Bandai-Namco datasets 1 + 2; split by take, stratified by (style, content), seed 0",
        "train_clips": int((ds.test == 0).sum()), "test_clips": int(ds.test.sum()),
        "train_windows": int(len(ds.window_ids("train"))), "steps": args.steps,
        "train_seconds_this_run": round(train_s, 1),
        "held_out": test, "training_split": train, "paper_table_1": PAPER,
        "config": {"train": dataclasses.asdict(cfg.train), "model": dataclasses.asdict(cfg.model),
                   "data": dataclasses.asdict(cfg.data), "scale_range": cfg.scale_range, "scale_prob": cfg.scale_prob},
    }
    out = run_dir("fdelta", args.run)
    write_json(out / "result.json", result)
    shutil.copy(workdir / "metrics.jsonl", out / "metrics.jsonl")
    held = {k: test[k] for k in ("precision", "recall", "scaled_precision", "scaled_recall")}
    write_json(out / "card.json", {"profile": ds.profile, "trained_on": TRAINED_ON, "licence": LICENCE,
                                   "held_out": held, "command": result["command"]})
    record_run("fdelta", args.run, **({"status": "study"} if rule else {}),
               recipe="paper" + "".join(f", labels {k} {v:g}" for k, v in rule.items()), steps=args.steps, command=result["command"], headline=held)
    print(json.dumps({k: test[k] for k in ("precision", "recall", "scaled_precision", "scaled_recall", "clips", "events")}, indent=2))


if __name__ == "__main__":
    main()

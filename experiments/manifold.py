"""Train a CVAE manifold variant on the Bandai-Namco training split and evaluate it on the held-out takes.

    python experiments/manifold.py --variant sequence [--config cpu] [--steps N] [--run NAME] [--resume]

The run's name says what it is (default ``<variant>-<config>``, e.g. ``sequence-cpu``; a recipe change gets
its own, e.g. ``sequence-cpu-cosine-lr``). Workdir: runs/manifold/<run> (resumable; checkpoints every 500
steps). Writes experiments/results/manifold/<run>/result.json (held-out metrics, velocity-based
reconstruction, 20 samples per hip trajectory), metrics.jsonl (the training metrics), run.json (for the
index) and card.json, the model card a release is exported with:

    jaxcontact export manifold --checkpoint runs/manifold/<run> --card experiments/results/manifold/<run>/card.json \
        --drift-gain K -o jaxcontact/data/models/manifold_bandai.msgpack

The card carries the held-out numbers at the drift gain chosen on the validation takes
(experiments/manifold_select.py) when that has run, else at k = 0. Models trained on Bandai-Namco data are
CC BY-NC 4.0.
"""

import argparse
import dataclasses
import json
import shutil
import time

from common import LICENCE, TRAINED_ON, bandai_folders, record_run, run_dir, selection_card, workdir as run_workdir, write_json

from jaxcontact import datasets as D
from jaxcontact.manifold import CONFIGS as PRESETS
from jaxcontact.manifold import evaluate_manifold, load as load_manifold, train_manifold


# flags that override a field of the model config / the training config (each flag is named after its field)
MODEL_FLAGS = ("velocity_integral_weight", "foot_contact_weight", "beta", "kl_reduction", "prior_fraction")
TRAIN_FLAGS = ("steps", "lr_schedule", "final_lr_fraction", "keep_checkpoints", "learning_rate", "warmup_steps")


def _command(args) -> str:
    """The command line that reproduces this run, with the flags it was given."""
    parts = ["python experiments/manifold.py", f"--variant {args.variant}", f"--config {args.config}"]
    for dest in ("steps", "run", *MODEL_FLAGS, "validation_fraction", *TRAIN_FLAGS[1:], "init_from"):
        v = getattr(args, dest)
        if v is not None and v != "":
            parts.append(f"--{dest.replace('_', '-')} {v:g}" if isinstance(v, float) else f"--{dest.replace('_', '-')} {v}")
    return " ".join(parts + (["--resume"] if args.resume else []))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", choices=("sequence", "frame", "nohip"), default="sequence")
    ap.add_argument("--config", choices=sorted(PRESETS), default="cpu")
    ap.add_argument("--steps", type=int)
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--eval-only", action="store_true", help="evaluate the workdir's latest checkpoint again")
    ap.add_argument("--run", default="", help="the run's name (default <variant>-<config>): runs/manifold/<run>, "
                                              "experiments/results/manifold/<run>/")
    ap.add_argument("--velocity-integral-weight", type=float, help="override the config's integrated-velocity weight")
    ap.add_argument("--foot-contact-weight", type=float, help="override the config's foot-contact weight")
    ap.add_argument("--beta", type=float, help="override the config's KL weight")
    ap.add_argument("--kl-reduction", choices=("mean", "sum"), help="override how the KL is reduced before β")
    ap.add_argument("--prior-fraction", type=float,
                    help="override the share of each batch decoded from z ~ N(0, I) (self-drift and foot-contact terms only)")
    ap.add_argument("--validation-fraction", type=float, help="override the share of training takes held out for validation")
    ap.add_argument("--lr-schedule", choices=("constant", "cosine"), help="override the config's learning-rate schedule")
    ap.add_argument("--final-lr-fraction", type=float, help="cosine: the last step's learning rate / the peak")
    ap.add_argument("--keep-checkpoints", type=int, help="keep this many checkpoints (default: the config's)")
    ap.add_argument("--learning-rate", type=float, help="override the config's peak learning rate")
    ap.add_argument("--warmup-steps", type=int, help="override the config's warm-up steps")
    ap.add_argument("--init-from", metavar="W", help="start from this manifold (a workdir or a .msgpack file, e.g. the "
                    "bundled one) instead of a random initialisation, with a fresh optimiser state")
    ap.add_argument("--step", type=int, help="with --eval-only: evaluate this kept checkpoint (writes <name>_<step>steps.json)")
    args = ap.parse_args()
    if args.step and not args.eval_only:
        ap.error("--step evaluates a kept checkpoint: use it with --eval-only")
    args.run = args.run or f"{args.variant}-{args.config}"
    data = bandai_folders()
    cfg = PRESETS[args.config]
    cfg = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, variant=args.variant))
    model_overrides = {k: getattr(args, k) for k in MODEL_FLAGS if getattr(args, k) is not None}
    train_overrides = {k: getattr(args, k) for k in TRAIN_FLAGS if getattr(args, k) is not None}
    cfg = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, **model_overrides),
                              train=dataclasses.replace(cfg.train, **train_overrides))
    if args.validation_fraction is not None:
        cfg = dataclasses.replace(cfg, validation_fraction=args.validation_fraction)
    workdir = run_workdir("manifold", args.run)
    ds = D.build_dataset(data, cfg.data)
    t0 = time.time()

    def report(step, m):
        prior = f"prior drift {m['prior_self_drift']:.4f}  " if "prior_self_drift" in m else ""
        print(f"step {step:6d}  loss {m['loss']:.4f}  rec {m['reconstruction']:.4f}  kl {m['kl']:.3f}  "
              f"drift {m.get('velocity_drift', float('nan')):.4f}  foot {m.get('foot_contact', float('nan')):.4f}  "
              f"{prior}|g| {m['grad_norm']:.3f}  {time.time() - t0:7.1f} s", flush=True)

    if not args.eval_only:
        start = None
        if args.init_from and not args.resume:  # a resumed run has its start in its checkpoints already
            start = load_manifold(args.init_from)
            start = dataclasses.replace(start, info={**start.info, "path": args.init_from})  # recorded as given
        train_manifold(ds, workdir, cfg, resume=args.resume, callback=report, init_from=start,
                       data_args={"data": ["bandai-namco-1", "bandai-namco-2"]})
    train_s = time.time() - t0
    model = load_manifold(workdir, step=args.step)
    t1 = time.time()
    res = evaluate_manifold(model, ds, split="test", samples=args.samples)
    res["eval_seconds"] = round(time.time() - t1, 1)
    out = {
        "command": _command(args),
        "variant": args.variant, "config": args.config, "train_seconds_this_run": round(train_s, 1),
        "steps": cfg.train.steps, "held_out": res,
        "train_config": dataclasses.asdict(cfg.train), "model_config": dataclasses.asdict(cfg.model),
        "random_offsets": cfg.random_offsets,
        "validation": model.info.get("validation"),
    }
    results = run_dir("manifold", args.run)
    path = results / (f"result_{args.step}steps.json" if args.step else "result.json")
    if args.step:  # a checkpoint on the way: the run's command, stopped at that step
        run = json.loads((results / "result.json").read_text()) if (results / "result.json").exists() else {}
        out.update({"command": run.get("command", out["command"]), "steps": args.step,
                    "train_seconds_this_run": None, "checkpoint_of_step": args.step,
                    "re_evaluated_by": f"python experiments/manifold.py --variant {args.variant} --run {args.run} "
                                       f"--eval-only --step {args.step}"})
    elif args.eval_only and path.exists():  # re-evaluating keeps the record of how the model was trained
        before = json.loads(path.read_text())
        out.update({k: before[k] for k in ("command", "train_seconds_this_run", "steps") if k in before})
        out["re_evaluated_by"] = "python experiments/manifold.py --eval-only"
    write_json(path, out)
    if args.step:
        print(json.dumps(res, indent=2))
        return
    shutil.copy(workdir / "metrics.jsonl", results / "metrics.jsonl")
    card = {"trained_on": TRAINED_ON, "licence": LICENCE, "command": out["command"], "held_out": res}
    selection = results / "selection.json"
    if selection.exists():  # the drift gain chosen on the validation takes (experiments/manifold_select.py)
        card.update(selection_card(json.loads(selection.read_text())))
    if "validation" in model.info:
        card["validation"] = model.info["validation"]
    write_json(results / "card.json", card)
    record_run("manifold", args.run, recipe=args.config, variant=args.variant, steps=cfg.train.steps,
               command=out["command"], headline={k: card["held_out"][k] for k in (
                   "contact_precision", "contact_recall", "foot_skating", "foot_skating_data", "drift_gain")})
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()

"""Choose the velocity-mode drift gain of a trained manifold on its validation takes, then score the
choice once on the held-out test takes.

    python experiments/manifold_select.py --run sequence-cpu [--variant sequence] [--gains 0 0.05 0.1 0.2 0.3]

The workdir (runs/manifold/<run>) must have been trained with a validation split
(``ManifoldTrainConfig.validation_fraction`` > 0, as the ``cpu`` preset is): its validation takes were
never trained on, and the test takes are not looked at until the gain is fixed. The gain with the
highest min(contact precision, contact recall) of prior samples on the validation windows wins (ties:
the smaller gain). Writes experiments/results/manifold/<run>/selection.json (selection_<step>steps.json with
--step).

    python experiments/manifold_select.py --run sequence-cpu-prior-rows-ft --step 500 --card

writes the model card a kept checkpoint is exported with (card_<step>steps.json: the run's training command,
the checkpoint's step, and the test numbers at the gain its selection chose), from the selection file,
evaluating nothing.
"""

import argparse
import json
import sys
import time

from common import bandai_folders, run_dir, selection_card, workdir as run_workdir, write_json

from jaxcontact import datasets as D
from jaxcontact.manifold import evaluate_manifold, load as load_manifold

KEYS = ("contact_precision", "contact_recall", "fmd_vel", "foot_skating", "foot_skating_data", "reconstruction_cm",
        "sample_diversity_cm", "feature_contact_precision", "feature_contact_recall", "windows")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", choices=("sequence", "frame", "nohip"), default="sequence")
    ap.add_argument("--run", required=True, help="the run's name (runs/manifold/<run>)")
    ap.add_argument("--gains", type=float, nargs="+", default=[0.0, 0.05, 0.1, 0.2, 0.3])
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--step", type=int, help="a kept checkpoint step (default: the latest)")
    ap.add_argument("--card", action="store_true", help="write the checkpoint's model card from its selection file")
    args = ap.parse_args()
    if args.card:
        return write_card(args.run, args.step)
    workdir = run_workdir("manifold", args.run)
    model = load_manifold(workdir, step=args.step)
    val = model.info.get("validation")
    if not val or not val.get("fraction"):
        sys.exit(f"{workdir} was trained without a validation split; nothing to choose on")
    config = json.loads((workdir / "config.json").read_text())
    ds = D.build_dataset(bandai_folders(), D.DatasetConfig(**config["data_config"]))
    ds = ds.with_validation(val["fraction"], val["seed"])
    rows = []
    for k in args.gains:
        t0 = time.time()
        r = evaluate_manifold(model, ds, split="val", samples=args.samples, rules=model.rules.replace(drift_gain=k))
        rows.append({"drift_gain": k, **{key: r[key] for key in KEYS}, "seconds": round(time.time() - t0, 1)})
        print(f"val  k={k:<5g} P {r['contact_precision']:.4f}  R {r['contact_recall']:.4f}  "
              f"Fv {r['foot_skating']:.3f} (data {r['foot_skating_data']:.3f})  Rec {r['reconstruction_cm']:.2f} cm",
              flush=True)
    best = max(rows, key=lambda r: (min(r["contact_precision"], r["contact_recall"]), -r["drift_gain"]))
    test = evaluate_manifold(model, ds, split="test", samples=args.samples,
                             rules=model.rules.replace(drift_gain=best["drift_gain"]))
    print(f"test k={best['drift_gain']:g} P {test['contact_precision']:.4f}  R {test['contact_recall']:.4f}  "
          f"Fv {test['foot_skating']:.3f} (data {test['foot_skating_data']:.3f})  Rec {test['reconstruction_cm']:.2f} cm")
    out = {
        "command": f"python experiments/manifold_select.py --variant {args.variant} --run {args.run} --gains "
                   + " ".join(f"{k:g}" for k in args.gains) + (f" --step {args.step}" if args.step else ""),
        "workdir_step": model.info.get("step"), "validation": val,
        "validation_clips": int(len(ds.clip_ids("val"))), "rule": "max min(P, R) on val, ties to the smaller gain",
        "val": rows, "chosen_drift_gain": best["drift_gain"], "test": test,
    }
    write_json(run_dir("manifold", args.run) / (f"selection_{args.step}steps.json" if args.step else "selection.json"), out)


def write_card(run: str, step: int | None):
    """The model card of the run's checkpoint of ``step`` (the latest without it) at its selection's gain."""
    results = run_dir("manifold", run)
    name = f"selection_{step}steps.json" if step else "selection.json"
    if not (results / name).is_file():
        sys.exit(f"{results / name} does not exist: run the selection first")
    sel = json.loads((results / name).read_text())
    base = json.loads((results / "card.json").read_text())  # written by experiments/manifold.py
    card = {"trained_on": base["trained_on"], "licence": base["licence"],
            "command": base["command"] + (f" (its checkpoint of step {sel['workdir_step']})" if step else ""),
            "checkpoint_of_step": sel["workdir_step"], **selection_card(sel), "validation": sel["validation"]}
    out = results / (f"card_{step}steps.json" if step else "card.json")
    write_json(out, card)
    print(f"{out}: held-out numbers at drift gain {sel['chosen_drift_gain']:g}")


if __name__ == "__main__":
    main()

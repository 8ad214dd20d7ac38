"""Re-check the bundled models against the held-out numbers recorded when they were trained, on the whole
test split of the Bandai-Namco take split (the test suite checks a small subset).

    python experiments/check_bundled.py [--models fdelta manifold classifier transfer] [--tolerance 1e-4]

Recorded numbers: f_δ, its model card (experiments/results/fdelta/paper-bandai/card.json, the same as the
bundled .json); the manifold at its bundled drift gain, its card; and at k = 0 (the paper's rule), the
run's result.json. Writes experiments/results/fdelta/paper-bandai/check.json and
experiments/results/manifold/sequence-cpu/check.json; exits non-zero if any number differs by more than
the tolerance (times the number, for numbers above 1). The style classifier and the generator are checked against their model cards (test clips
and windows; the 256 test pairs of the three experiments and the z-swap), written to
experiments/results/transfer/classifier-default/check.json and experiments/results/transfer/<run>/check.json (the
generator's run, read from its card).
"""

import argparse
import json
import sys
import time

from common import RESULTS, bandai_folders, bundled_run, write_json

import jaxcontact as jc
from jaxcontact import datasets as D
from jaxcontact.fdelta import clip_arrays, evaluate_contact
from jaxcontact.manifold import evaluate_manifold
from jaxcontact.transfer import DEFAULT_TRANSFER

FDELTA_KEYS = ("precision", "recall", "scaled_precision", "scaled_recall")
MODELS = ("fdelta", "manifold", "classifier", "transfer")
MANIFOLD_KEYS = ("contact_precision", "contact_recall", "fmd_vel", "foot_skating", "foot_skating_data",
                 "reconstruction_cm", "projection_contact_precision", "projection_contact_recall",
                 "sample_diversity_cm", "feature_contact_precision", "feature_contact_recall")


def compare(name, got, ref, keys, tol):
    def diff(a, b):  # a metric an experiment does not define (None) must stay undefined
        return 0.0 if a is None and b is None else float("inf") if a is None or b is None else abs(a - b)

    rows = [{"metric": k, "recorded": ref[k], "now": got[k], "difference": diff(got[k], ref[k])} for k in keys]
    worst = max(r["difference"] for r in rows)
    # relative for numbers above 1 (an FMD of 400 in float32 moves by 1e-4 with the order of a sum)
    passed = all(r["difference"] <= tol * max(1.0, abs(r["recorded"] or 0.0)) for r in rows)
    print(f"{name}: largest difference {worst:.2e} over {len(rows)} numbers" + ("" if passed else "  FAILED"))
    return {"rows": rows, "max_difference": worst, "tolerance": tol, "passed": passed}


TRANSFER_KEYS = ("xz_cm", "angle_rad", "sa", "style_probability", "fmd", "contact_precision", "contact_recall",
                 "foot_skating", "foot_skating_data")


def check_fdelta_manifold(ds, models, tol):
    ok = True
    fd, mf = jc.load_fdelta(), jc.load_manifold()
    if "fdelta" in models:
        out_f = {"command": "python experiments/check_bundled.py",
                 "test": compare("f_δ", evaluate_contact(fd, clip_arrays(ds, "test")), fd.info["held_out"], FDELTA_KEYS, tol)}
        write_json(RESULTS / "fdelta" / "paper-bandai" / "check.json", out_f)
        ok &= out_f["test"]["passed"]
    if "manifold" in models:
        t0 = time.time()
        at_k = evaluate_manifold(mf, ds, split="test")
        at_0 = evaluate_manifold(mf, ds, split="test", rules=jc.InferenceRules.paper())
        recorded_0 = json.loads((RESULTS / "manifold" / "sequence-cpu" / "result.json").read_text())["held_out"]
        out_m = {"command": "python experiments/check_bundled.py",
                 f"k={mf.rules.drift_gain:g}": compare(f"manifold, k = {mf.rules.drift_gain:g}", at_k, mf.info["held_out"], MANIFOLD_KEYS, tol),
                 "k=0": compare("manifold, k = 0", at_0, recorded_0, MANIFOLD_KEYS, tol),
                 "seconds": round(time.time() - t0, 1)}
        write_json(RESULTS / "manifold" / "sequence-cpu" / "check.json", out_m)
        ok &= all(v["passed"] for k, v in out_m.items() if k.startswith("k="))
    return ok


def check_classifier_transfer(ds, models, tol):
    from jaxcontact.classifier import evaluate_classifier
    from jaxcontact.evaluation.transfer import evaluate_transfer

    ok = True
    clf = jc.load_style_classifier()
    if "classifier" in models:
        got = evaluate_classifier(clf, ds, "test")
        ref = clf.info["held_out"]
        out = {"command": "python experiments/check_bundled.py --models classifier",
               "test": compare("style classifier", got, ref, ("clip_accuracy", "window_accuracy"), tol),
               "confusion_equal": got["confusion"] == ref["confusion"]}
        write_json(RESULTS / "transfer" / "classifier-default" / "check.json", out)
        ok &= out["test"]["passed"] and out["confusion_equal"]
    if "transfer" in models:
        t0 = time.time()
        model = jc.load_transfer()
        ref = model.info["held_out"]
        got = evaluate_transfer(model, clf, ds, split=ref["split"], pairs=ref["pairs"])
        out = {"command": "python experiments/check_bundled.py --models transfer"}
        for exp in ("style", "contact", "trajectory"):
            for f in got[exp]:
                out[f"{exp} {f}"] = compare(f"generator, {exp} {f}", got[exp][f], ref[exp][f], TRANSFER_KEYS, tol)
        out["zswap"] = compare("z-swap", got["zswap"], ref["zswap"], TRANSFER_KEYS, tol)
        out["seconds"] = round(time.time() - t0, 1)
        run = bundled_run(DEFAULT_TRANSFER)  # the run it was exported from
        write_json(RESULTS / "transfer" / run / "check.json", out)
        ok &= all(v["passed"] for v in out.values() if isinstance(v, dict))
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--models", nargs="+", choices=MODELS, default=list(MODELS))
    ap.add_argument("--tolerance", type=float, default=1e-4)
    args = ap.parse_args()
    ds = D.build_dataset(bandai_folders(), D.DatasetConfig())
    ok = check_fdelta_manifold(ds, args.models, args.tolerance) & check_classifier_transfer(ds, args.models, args.tolerance)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()

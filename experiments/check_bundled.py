"""Re-check the bundled f_δ and manifold against the held-out numbers recorded when they were trained, on
the whole test split of the Bandai-Namco take split (the test suite checks a small subset).

    python experiments/check_bundled.py [--tolerance 1e-4]

Recorded numbers: f_δ, its model card (experiments/results/fdelta/paper-bandai/card.json, the same as the
bundled .json); the manifold at its bundled drift gain, its card; and at k = 0 (the paper's rule), the
run's result.json. Writes experiments/results/fdelta/paper-bandai/check.json and
experiments/results/manifold/sequence-cpu/check.json; exits non-zero if any number differs by more than
the tolerance.
"""

import argparse
import json
import sys
import time

from common import RESULTS, bandai_folders, write_json

import jaxcontact as jc
from jaxcontact import datasets as D
from jaxcontact.fdelta import clip_arrays, evaluate_contact
from jaxcontact.manifold import evaluate_manifold

FDELTA_KEYS = ("precision", "recall", "scaled_precision", "scaled_recall")
MANIFOLD_KEYS = ("contact_precision", "contact_recall", "fmd_vel", "foot_skating", "foot_skating_data",
                 "reconstruction_cm", "projection_contact_precision", "projection_contact_recall",
                 "sample_diversity_cm", "feature_contact_precision", "feature_contact_recall")


def compare(name, got, ref, keys, tol):
    rows = [{"metric": k, "recorded": ref[k], "now": got[k], "difference": abs(got[k] - ref[k])} for k in keys]
    worst = max(r["difference"] for r in rows)
    print(f"{name}: largest difference {worst:.2e} over {len(rows)} numbers" + ("" if worst <= tol else "  FAILED"))
    return {"rows": rows, "max_difference": worst, "passed": worst <= tol}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tolerance", type=float, default=1e-4)
    args = ap.parse_args()
    t0 = time.time()
    fd, mf = jc.load_fdelta(), jc.load_manifold()
    ds = D.build_dataset(bandai_folders(), D.DatasetConfig())
    out_f = {"command": "python experiments/check_bundled.py",
             "test": compare("f_δ", evaluate_contact(fd, clip_arrays(ds, "test")), fd.info["held_out"], FDELTA_KEYS,
                             args.tolerance)}
    write_json(RESULTS / "fdelta" / "paper-bandai" / "check.json", out_f)
    at_k = evaluate_manifold(mf, ds, split="test")
    at_0 = evaluate_manifold(mf, ds, split="test", drift_gain=0.0)
    recorded_0 = json.loads((RESULTS / "manifold" / "sequence-cpu" / "result.json").read_text())["held_out"]
    out_m = {"command": "python experiments/check_bundled.py",
             f"k={mf.drift_gain:g}": compare(f"manifold, k = {mf.drift_gain:g}", at_k, mf.info["held_out"], MANIFOLD_KEYS,
                                             args.tolerance),
             "k=0": compare("manifold, k = 0", at_0, recorded_0, MANIFOLD_KEYS, args.tolerance),
             "seconds": round(time.time() - t0, 1)}
    write_json(RESULTS / "manifold" / "sequence-cpu" / "check.json", out_m)
    ok = out_f["test"]["passed"] and all(v["passed"] for k, v in out_m.items() if k.startswith("k="))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()

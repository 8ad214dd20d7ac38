"""Retrain every bundled default on the shared Bandai-Namco training split and write it into the package.

    python experiments/train_defaults.py                    # every stage, in order, resuming where it stopped
    python experiments/train_defaults.py --stages classifier transfer
    python experiments/train_defaults.py --dry-run          # print the commands, run nothing

Stages, each a list of the committed commands the bundled models were made with (the model cards in
``jaxcontact/data/models/*.json`` name them):

1. ``fdelta``: f_δ, 20,000 steps (``experiments/fdelta.py``), exported with its card.
2. ``manifold``: the sequence-level ``cpu`` manifold, 12,000 steps (``experiments/manifold.py``), its drift
   gain chosen on validation takes (``experiments/manifold_select.py``; the gain is read from the selection
   it writes), exported with its card.
3. ``classifier``: the style classifier (``jaxcontact train-style-classifier``) and its held-out accuracy.
4. ``transfer``: the generator trained with the bundled manifold and f_δ frozen (so after stages 1-2)
   (``jaxcontact train-transfer``): the ``cpu-residual`` configuration from a random start (3,000 steps), then
   six 400-step stages continued with ``--init-from``, the style loss weighted 100 in the first four and 300
   in the last two (the departures the bundled generator has), its held-out evaluation at the drift gain and
   with the dials its file carries (0.1, "path", "timing"), then both it and the classifier exported into the package with their cards and the test
   suite's subset numbers re-recorded (``experiments/transfer.py bundle``).

Training commands resume from their workdirs in ``runs/`` (orbax checkpoints), so a stopped run picks up
where it was; a stage that finished is recorded in ``runs/train_defaults.json`` with the SHA-256 of the files
it wrote and is skipped next time (``--force`` reruns it). Every model trained here on Bandai-Namco data is
CC BY-NC 4.0, as the data; the cards say so. The generator's seven runs took 117.9 min in all on this project's
2-core CPU (63.7 min, then 8.3-9.4 min per stage); the manifold's 12,000 steps are the longest stage (run in resumed parts; its log is in
``experiments/results/manifold/sequence-cpu/``).
"""

import argparse
import hashlib
import json
import subprocess
import sys
import time
from pathlib import Path

from common import RESULTS, ROOT, RUNS, bandai_folders

from jaxcontact.io.storage import atomic_write

MODELS = ROOT / "jaxcontact" / "data" / "models"
STATE = RUNS / "train_defaults.json"
STAGES = ("fdelta", "manifold", "classifier", "transfer")
# the bundled generator: the residual hip head from a random start, then six style stages (L_style 100 four
# times, then 300 twice), reconstructed at drift gain 0.1: three departures (experiments/results/transfer/README.md)
BASE_TRANSFER = "runs/transfer/cpu-residual-scratch4"
STYLE_STAGES = [("cpu-residual-scratch4-then-style2", 2, 100), ("cpu-residual-scratch4-then-style3", 3, 100),
                ("cpu-residual-scratch4-then-style4", 4, 100), ("cpu-residual-scratch4-then-style5", 5, 100),
                ("cpu-residual-scratch4-then-style5-style300", 6, 300),
                ("cpu-residual-scratch4-then-style5-style300-2", 7, 300)]
BUNDLED_TRANSFER = f"runs/transfer/{STYLE_STAGES[-1][0]}"
TRANSFER_DRIFT_GAIN = "0.1"  # chosen on the validation pairs (the results README, "The bundled generator, inside the budget")
# the trajectory dial moves the hip's slow part and the contact dial the rest of it (two departures), chosen on
# the validation dials (the results README, "The trajectory and contact dials through the hip"); the trajectory dial anchored on the content's own path since 2026-12-24 (docs/transfer.md, "Visible style, whole clips")
TRANSFER_DIALS = ["--trajectory-dial", "anchored", "--contact-dial", "timing"]
PY = sys.executable


def _data_args():
    return ["--data", *[str(p) for p in bandai_folders()]]


def _resume(workdir, init_from=None):
    """At run time: ``--resume`` when ``workdir`` has checkpoints; otherwise nothing, or ``--init-from``
    for a run continued from another."""

    def flag():
        if (ROOT / workdir / "checkpoints").is_dir() and any((ROOT / workdir / "checkpoints").iterdir()):
            return ["--resume"]
        return [] if init_from is None else ["--init-from", init_from]

    flag.dry = f"[--resume{'' if init_from is None else ' | --init-from ' + init_from}]"
    return flag


def _chosen_gain() -> str:
    sel = json.loads((RESULTS / "manifold" / "sequence-cpu" / "selection.json").read_text())
    return f"{sel['chosen_drift_gain']:g}"


def stage_commands(stage: str):
    """The commands of a stage (callables stand for values read from an earlier command's output), and the
    package files it writes."""
    jc = ["jaxcontact"]
    if stage == "fdelta":
        return [[PY, "experiments/fdelta.py", "--steps", "20000", _resume("runs/fdelta/paper-bandai")],
                jc + ["export", "fdelta", "--checkpoint", "runs/fdelta/paper-bandai", "--card",
                      "experiments/results/fdelta/paper-bandai/card.json", "-o", "jaxcontact/data/models/fdelta_bandai.msgpack"]
                ], ["fdelta_bandai.msgpack", "fdelta_bandai.json"]
    if stage == "manifold":
        return [[PY, "experiments/manifold.py", "--variant", "sequence", "--config", "cpu", "--steps", "12000", "--run",
                 "sequence-cpu", "--keep-checkpoints", "25", _resume("runs/manifold/sequence-cpu")],
                [PY, "experiments/manifold_select.py", "--variant", "sequence", "--run", "sequence-cpu", "--gains", "0",
                 "0.05", "0.1", "0.2", "0.3"],
                jc + ["export", "manifold", "--checkpoint", "runs/manifold/sequence-cpu", "--card",
                      "experiments/results/manifold/sequence-cpu/card.json", "--drift-gain", _chosen_gain, "-o",
                      "jaxcontact/data/models/manifold_bandai.msgpack"]
                ], ["manifold_bandai.msgpack", "manifold_bandai.json"]
    if stage == "classifier":
        return [jc + ["train-style-classifier", *_data_args(), "--workdir", "runs/classifier/default",
                      _resume("runs/classifier/default")],
                [PY, "experiments/transfer.py", "classifier", "--run", "default"]], []
    if stage == "transfer":
        cmds = [jc + ["train-transfer", *_data_args(), "--config", "cpu-residual", "--steps", "3000", "--workdir",
                      BASE_TRANSFER, _resume(BASE_TRANSFER)]]
        prev = BASE_TRANSFER
        for name, seed, weight in STYLE_STAGES:
            work = f"runs/transfer/{name}"
            cmds.append(jc + ["train-transfer", *_data_args(), "--config", "cpu-residual", "--steps", "400",
                              "--learning-rate", "3e-4", "--warmup-steps", "50", "--seed", str(seed), "--loss-weight",
                              f"style={weight}", "--workdir", work, _resume(work, init_from=prev)])
            prev = work
        run = Path(BUNDLED_TRANSFER).name
        return cmds + [
            [PY, "experiments/transfer.py", "eval", "--run", run, "--drift-gain", TRANSFER_DRIFT_GAIN, *TRANSFER_DIALS],
            [PY, "experiments/transfer.py", "bundle", "--run", run, "--classifier", "default", "--drift-gain",
             TRANSFER_DRIFT_GAIN, *TRANSFER_DIALS]
        ], ["transfer_bandai.msgpack", "transfer_bandai.json", "style_classifier_bandai.msgpack",
            "style_classifier_bandai.json"]
    raise ValueError(f"unknown stage {stage!r}; the stages are {STAGES}")


def sha256(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def resolved(cmd, dry: bool):
    out = []
    for a in cmd:
        if callable(a):
            v = getattr(a, "dry", "<from the selection>") if dry else a()
            out += v if isinstance(v, list) else [v]
        else:
            out.append(a)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--stages", nargs="+", choices=STAGES, default=list(STAGES))
    ap.add_argument("--dry-run", action="store_true", help="print the commands and run nothing")
    ap.add_argument("--force", action="store_true", help="rerun stages recorded as finished")
    args = ap.parse_args()
    state = json.loads(STATE.read_text()) if STATE.is_file() else {}
    for stage in [s for s in STAGES if s in args.stages]:
        cmds, outputs = stage_commands(stage)
        if stage in state and not args.force and not args.dry_run:
            print(f"[{stage}] finished {state[stage]['finished']}; skipped (--force reruns it)")
            continue
        t0 = time.time()
        for cmd in cmds:
            shown = resolved(cmd, args.dry_run)
            print(f"[{stage}] {' '.join(shown)}", flush=True)
            if not args.dry_run:
                subprocess.run(shown, check=True, cwd=ROOT)
        if args.dry_run:
            continue
        state[stage] = {"finished": time.strftime("%Y-%m-%d %H:%M:%S"), "hours": round((time.time() - t0) / 3600, 2),
                        "commands": [" ".join(resolved(c, False)) for c in cmds],
                        "wrote": {f"jaxcontact/data/models/{n}": sha256(MODELS / n) for n in outputs}}
        STATE.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(STATE, json.dumps(state, indent=2).encode())
    if not args.dry_run:
        print(f"stages recorded in {STATE}; re-check every bundled model: python experiments/check_bundled.py")


if __name__ == "__main__":
    main()

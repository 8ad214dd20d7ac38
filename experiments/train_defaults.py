"""Retrain every bundled default on the shared Bandai-Namco training split and write it into the package.

    python experiments/train_defaults.py                    # every stage, in order, resuming where it stopped
    python experiments/train_defaults.py --stages classifier transfer
    python experiments/train_defaults.py --dry-run          # print the commands, run nothing
    python experiments/train_defaults.py --out DIR [--config paper]   # into DIR, the package untouched

With ``--out DIR`` (what ``jaxcontact reproduce --train -o DIR`` runs) the workdirs go to ``DIR/runs``, the
result files to ``DIR/results`` and the exported models to ``DIR/models`` (the generator trained through the
manifold and f_δ of ``DIR/models``), and the test suite's subset numbers are not re-recorded. ``--config paper``
trains the paper-size networks instead (``paper`` configurations of the manifold and the generator, 100,000
steps each, one generator run from a random start, evaluated and exported at its manifold's chosen gain and
the paper's code dials; f_δ and the classifier are the same at either size): days on this project's 2-core
CPU, hours on one GPU by estimate; only ``--out`` takes it, as the package ships the ``cpu`` models.
``--config tiny`` (``--out`` only) runs the same commands with the ``tiny`` configurations and a few steps
each: minutes, models of no use, to check that the recipe runs end to end.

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
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from common import ROOT, bandai_folders

from jaxcontact.io.storage import atomic_write

STAGES = ("fdelta", "manifold", "classifier", "transfer")
CONFIGS = ("cpu", "paper", "tiny")
# the bundled generator: the residual hip head from a random start, then six style stages (L_style 100 four
# times, then 300 twice), reconstructed at drift gain 0.1: three departures (experiments/results/transfer/README.md)
BASE_TRANSFER = "cpu-residual-scratch4"
STYLE_STAGES = [("cpu-residual-scratch4-then-style2", 2, 100), ("cpu-residual-scratch4-then-style3", 3, 100),
                ("cpu-residual-scratch4-then-style4", 4, 100), ("cpu-residual-scratch4-then-style5", 5, 100),
                ("cpu-residual-scratch4-then-style5-style300", 6, 300),
                ("cpu-residual-scratch4-then-style5-style300-2", 7, 300)]
BUNDLED_TRANSFER = STYLE_STAGES[-1][0]
TRANSFER_DRIFT_GAIN = "0.1"  # chosen on the validation pairs (the results README, "The bundled generator, inside the budget")
# the trajectory dial moves the hip's slow part and the contact dial the rest of it (two departures), chosen on
# the validation dials (the results README, "The trajectory and contact dials through the hip"); the trajectory dial anchored on the content's own path since 2026-12-24 (docs/transfer.md, "Visible style, whole clips")
TRANSFER_DIALS = ["--trajectory-dial", "anchored", "--contact-dial", "timing"]
PY = sys.executable


@dataclass(frozen=True)
class Where:
    """Where a retraining writes: workdirs, result files, exported models; ``config`` its size."""

    runs: Path
    results: Path
    models: Path
    config: str = "cpu"

    @classmethod
    def of(cls, out: Path | None, config: str = "cpu") -> "Where":
        if out is None:
            return cls(ROOT / "runs", ROOT / "experiments" / "results", ROOT / "jaxcontact" / "data" / "models", config)
        out = out.resolve()
        return cls(out / "runs", out / "results", out / "models", config)

    @property
    def in_package(self) -> bool:
        return self.models == ROOT / "jaxcontact" / "data" / "models"

    def env(self) -> dict:
        return {**os.environ, "JAXCONTACT_RUNS": str(self.runs), "JAXCONTACT_RESULTS": str(self.results)}


def _data_args():
    return ["--data", *[str(p) for p in bandai_folders()]]


def _resume(workdir: Path, init_from: Path | None = None):
    """At run time: ``--resume`` when ``workdir`` has checkpoints; otherwise nothing, or ``--init-from``
    for a run continued from another."""

    def flag():
        if (workdir / "checkpoints").is_dir() and any((workdir / "checkpoints").iterdir()):
            return ["--resume"]
        return [] if init_from is None else ["--init-from", str(init_from)]

    flag.dry = f"[--resume{'' if init_from is None else ' | --init-from ' + str(init_from)}]"
    return flag


def _chosen_gain(where: Where, run: str):
    def gain():
        sel = json.loads((where.results / "manifold" / run / "selection.json").read_text())
        return f"{sel['chosen_drift_gain']:g}"

    gain.dry = "<the gain its selection chose>"
    return gain


def stage_commands(stage: str, where: Where):
    """The commands of a stage (callables stand for values read from an earlier command's output), and the
    model files it writes into ``where.models``."""
    jc, W, R, M = ["jaxcontact"], where.runs, where.results, where.models
    paper, tiny = where.config == "paper", where.config == "tiny"
    if stage == "fdelta":
        return [[PY, "experiments/fdelta.py", "--steps", "20" if tiny else "20000", _resume(W / "fdelta" / "paper-bandai")],
                jc + ["export", "fdelta", "--checkpoint", str(W / "fdelta" / "paper-bandai"), "--card",
                      str(R / "fdelta" / "paper-bandai" / "card.json"), "-o", str(M / "fdelta_bandai.msgpack")]
                ], ["fdelta_bandai.msgpack", "fdelta_bandai.json"]
    if stage == "manifold":
        run, steps = {"paper": ("sequence-paper", "100000"), "cpu": ("sequence-cpu", "12000"),
                      "tiny": ("sequence-tiny", "20")}[where.config]
        samples = ["--samples", "2"] if tiny else []
        val = ["--validation-fraction", "0.1"] if tiny else []  # the tiny configuration holds out none itself
        return [[PY, "experiments/manifold.py", "--variant", "sequence", "--config", where.config, "--steps", steps,
                 "--run", run, "--keep-checkpoints", "25", *samples, *val, _resume(W / "manifold" / run)],
                [PY, "experiments/manifold_select.py", "--variant", "sequence", "--run", run, "--gains", "0",
                 "0.05", "0.1", "0.2", "0.3", *samples],
                # the card carries the held-out numbers at the chosen gain, as the export requires
                [PY, "experiments/manifold_select.py", "--variant", "sequence", "--run", run, "--card"],
                jc + ["export", "manifold", "--checkpoint", str(W / "manifold" / run), "--card",
                      str(R / "manifold" / run / "card.json"), "--drift-gain", _chosen_gain(where, run), "-o",
                      str(M / "manifold_bandai.msgpack")]
                ], ["manifold_bandai.msgpack", "manifold_bandai.json"]
    if stage == "classifier":
        small = ["--config", "tiny", "--steps", "20"] if tiny else []
        return [jc + ["train-style-classifier", *_data_args(), *small, "--workdir", str(W / "classifier" / "default"),
                      _resume(W / "classifier" / "default")],
                [PY, "experiments/transfer.py", "classifier", "--run", "default"]], []
    if stage == "transfer":
        frozen = [] if where.in_package else ["--manifold", str(M / "manifold_bandai.msgpack"), "--contact-net",
                                              str(M / "fdelta_bandai.msgpack")]
        out = [] if where.in_package else ["--models", str(M)]
        files = ["transfer_bandai.msgpack", "transfer_bandai.json", "style_classifier_bandai.msgpack",
                 "style_classifier_bandai.json"]
        if paper or tiny:  # the paper's recipe: one run from a random start, at the manifold's gain and the code dials
            work = W / "transfer" / where.config
            return [jc + ["train-transfer", *_data_args(), *frozen, "--config", where.config, "--workdir", str(work),
                          _resume(work)],
                    [PY, "experiments/transfer.py", "eval", "--run", where.config],
                    [PY, "experiments/transfer.py", "bundle", "--run", where.config, "--classifier", "default", *out]], files
        base = W / "transfer" / BASE_TRANSFER
        cmds = [jc + ["train-transfer", *_data_args(), *frozen, "--config", "cpu-residual", "--steps", "3000",
                      "--workdir", str(base), _resume(base)]]
        prev = base
        for name, seed, weight in STYLE_STAGES:
            work = W / "transfer" / name
            cmds.append(jc + ["train-transfer", *_data_args(), *frozen, "--config", "cpu-residual", "--steps", "400",
                              "--learning-rate", "3e-4", "--warmup-steps", "50", "--seed", str(seed), "--loss-weight",
                              f"style={weight}", "--workdir", str(work), _resume(work, init_from=prev)])
            prev = work
        return cmds + [
            [PY, "experiments/transfer.py", "eval", "--run", BUNDLED_TRANSFER, "--drift-gain", TRANSFER_DRIFT_GAIN,
             *TRANSFER_DIALS],
            [PY, "experiments/transfer.py", "bundle", "--run", BUNDLED_TRANSFER, "--classifier", "default", "--drift-gain",
             TRANSFER_DRIFT_GAIN, *TRANSFER_DIALS, *out]
        ], files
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
    ap.add_argument("--out", type=Path, metavar="DIR", help="train into DIR/runs, DIR/results and DIR/models, the "
                    "package untouched (default: runs/, experiments/results/ and the package's models)")
    ap.add_argument("--config", choices=CONFIGS, default="cpu", help="cpu: the bundled models' recipe (default); "
                    "paper: the paper-size networks; tiny: the same commands at a few steps, to check the recipe "
                    "(both with --out only)")
    args = ap.parse_args()
    if args.config != "cpu" and args.out is None:
        ap.error(f"--config {args.config} trains into --out DIR only (the package ships the cpu models)")
    where = Where.of(args.out, args.config)
    if not args.dry_run:
        for d in (where.runs, where.results, where.models):
            d.mkdir(parents=True, exist_ok=True)
    state_path = where.runs / f"train_defaults{'' if args.config == 'cpu' else '-' + args.config}.json"
    state = json.loads(state_path.read_text()) if state_path.is_file() else {}
    for stage in [s for s in STAGES if s in args.stages]:
        cmds, outputs = stage_commands(stage, where)
        if stage in state and not args.force and not args.dry_run:
            print(f"[{stage}] finished {state[stage]['finished']}; skipped (--force reruns it)")
            continue
        t0 = time.time()
        for cmd in cmds:
            shown = resolved(cmd, args.dry_run)
            print(f"[{stage}] {' '.join(shown)}", flush=True)
            if not args.dry_run:
                subprocess.run(shown, check=True, cwd=ROOT, env=where.env())
        if args.dry_run:
            continue
        state[stage] = {"finished": time.strftime("%Y-%m-%d %H:%M:%S"), "hours": round((time.time() - t0) / 3600, 2),
                        "config": args.config, "commands": [" ".join(resolved(c, False)) for c in cmds],
                        "wrote": {n: sha256(where.models / n) for n in outputs}}
        atomic_write(state_path, json.dumps(state, indent=2).encode())
    if not args.dry_run:
        print(f"stages recorded in {state_path}" + ("; re-check every bundled model: python experiments/check_bundled.py"
                                                    if where.in_package else f"; the models are in {where.models}"))


if __name__ == "__main__":
    main()

"""``jaxcontact reproduce``: the paper's tables, ours beside them, from the committed result files
(``--from-results``) or with the bundled models' evaluations re-run first."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from . import UsageError


def _data_folders(args) -> list[Path]:
    from ..datasets import mocap_dir

    folders = [Path(d) for d in args.data] if args.data else [mocap_dir() / "bandai-namco-1", mocap_dir() / "bandai-namco-2"]
    missing = [str(d) for d in folders if not d.is_dir()]
    if missing:
        raise UsageError(f"--data: no such folder {', '.join(missing)} (the Bandai-Namco datasets 1 and 2 the bundled "
                         "models were evaluated on; default ../shared/mocap/bandai-namco-1 and -2, or $JAXCONTACT_MOCAP)")
    return folders


def cmd_reproduce(args) -> int:
    from ..evaluation import reproduce

    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UsageError(f"-o {out}: is a file; give a folder")
    if not out.parent.is_dir():
        raise UsageError(f"-o {out}: the folder {out.parent} does not exist")
    results = Path(args.results) if args.results else reproduce.default_results()
    if results is None or not results.is_dir():
        raise UsageError(f"--results {results or ''}: no results folder (give the experiments/results folder of a "
                         "source checkout)".replace("--results : ", "--results: "))
    if args.train and (args.from_results or args.data):
        raise UsageError("--train re-trains on the shared Bandai-Namco folders and evaluates on them; it takes "
                         "neither --from-results nor --data")
    if args.config != "cpu" and not args.train:
        raise UsageError("--config applies to --train")
    script = reproduce.train_script()
    if args.train and script is None:
        raise UsageError("--train runs experiments/train_defaults.py of a source checkout; this package is not one")
    rerun, note = None, None
    if not args.from_results:
        if args.pairs < 1 or args.samples < 1:
            raise UsageError(f"--pairs and --samples must be at least 1, got {args.pairs} and {args.samples}")
        folders = _data_folders(args)
        from .. import datasets
        from .progress import StageProgress

        out.mkdir(exist_ok=True)
        rerun = out / "results"
        t0 = time.perf_counter()
        models = None if args.train else reproduce.load_models()
        if args.train:  # the recipe's own commands, each showing its progress; resumes where a stopped run left off
            train = out / "train"
            print(f"re-training the four models ({args.config} recipe) into {train}", file=sys.stderr, flush=True)
            subprocess.run([sys.executable, str(script), "--out", str(train), "--config", args.config], check=True,
                           cwd=script.parents[1])
            models = reproduce.load_models(train / "models")
            note = (f"The re-run rows are of models re-trained by `jaxcontact reproduce --train --config {args.config}` "
                    f"(their files in `{train / 'models'}`), not the bundled ones" +
                    ("; the row texts that say `cpu configuration` are of the paper-size networks here." if
                     args.config == "paper" else "."))
        prog = StageProgress(unit="evaluation")
        try:
            # the windows of the manifold the models run through (the bundled one's: 64 frames)
            ds = datasets.build_dataset(folders, datasets.DatasetConfig(window=models["manifold"].window), progress=prog)
            seconds = reproduce.rerun_evaluations(rerun, ds, only=tuple(args.only), pairs=args.pairs,
                                                  samples=args.samples, models=models, progress=prog)
        finally:
            prog.close()
        diff = reproduce.compare_results(rerun, results)
        summary = {"data": [str(d) for d in folders], "pairs": args.pairs, "samples": args.samples,
                   "models": f"re-trained, {args.config} recipe: {out / 'train' / 'models'}" if args.train else "bundled",
                   "seconds": {k: round(v, 1) for k, v in seconds.items()}, "total_seconds": round(time.perf_counter() - t0, 1),
                   "against_committed": diff}
        from ..io.storage import write_json_atomic

        write_json_atomic(out / "rerun.json", summary)
        for rel, d in diff.items():
            worst = "no committed file" if d["max_difference"] is None else (
                f"largest difference {d['max_difference']:.2e} over {d['shared']} numbers ({d['worst']})")
            print(f"re-ran {rel} in {seconds[rel]:.0f} s: {worst}")
    tables = reproduce.build_tables(results, rerun)
    out.mkdir(exist_ok=True)
    md, js = reproduce.write_tables(tables, out, note)
    for t in tables:
        kinds = [r.kind for r in t.rows]
        missing = sum(r.missing is not None for r in t.rows)
        fresh = sum(r.source.startswith("re-run") for r in t.rows)
        print(f"{t.ref:<14} {kinds.count('paper'):>3} rows of the paper, {len(kinds) - kinds.count('paper') - missing:>2} "
              f"of ours ({fresh} re-run), {missing} without a run  ({t.title})")
    print(f"wrote {md} and {js}" + (f" (re-run results in {rerun}, compared in {out / 'rerun.json'})" if rerun else ""))
    return 0

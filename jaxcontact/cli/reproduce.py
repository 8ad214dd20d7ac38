"""``jaxcontact reproduce``: the paper's tables, ours beside them, from the committed result files."""

from __future__ import annotations

from pathlib import Path

from . import UsageError


def cmd_reproduce(args) -> int:
    from ..evaluation import reproduce

    if not args.from_results:
        raise UsageError("reproduce re-runs evaluations only with --from-results for now: re-running them from the "
                         "bundled models is not available yet (each row's source names its result file, whose "
                         "folder holds the command that made it)")
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UsageError(f"-o {out}: is a file; give a folder")
    if not out.parent.is_dir():
        raise UsageError(f"-o {out}: the folder {out.parent} does not exist")
    results = Path(args.results) if args.results else reproduce.default_results()
    if results is None or not results.is_dir():
        raise UsageError(f"--results {results or ''}: no results folder (give the experiments/results folder of a "
                         "source checkout)".replace("--results : ", "--results: "))
    tables = reproduce.build_tables(results)
    out.mkdir(exist_ok=True)
    md, js = reproduce.write_tables(tables, out)
    for t in tables:
        kinds = [r.kind for r in t.rows]
        missing = sum(r.missing is not None for r in t.rows)
        print(f"{t.ref:<14} {kinds.count('paper'):>3} rows of the paper, {len(kinds) - kinds.count('paper') - missing:>2} "
              f"of ours, {missing} without a run  ({t.title})")
    print(f"wrote {md} and {js}")
    return 0

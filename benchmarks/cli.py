"""First and second call of the model commands, each in a fresh process, with JAX's persistent
compilation cache starting empty: ``project`` and ``sample -n 3`` of a 13 s held-out Bandai walk,
``contacts --predict`` of the same walk, and one added step by ``edit-contacts`` with each objective (Eq. 6, the
default, and ``--objective feet``; exit status 1, an edit not realised, counts as a run). The second call finds
the first one's compiled programs on disk (and the contact edit's exported programs, ``jaxcontact.core.exported``).

    python benchmarks/cli.py [--clip FILE] [--repeats 1]

Prints a Markdown table (wall seconds per call, including process start and imports; CPU float32).
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = Path("bandai-namco-2") / "data" / "dataset-2_walk_elderly_017.bvh.gz"  # a test take, 12.97 s


def timed(args, env):
    t = time.perf_counter()
    rc = subprocess.run([sys.executable, "-m", "jaxcontact", *args], env=env, stdout=subprocess.DEVNULL,
                        stderr=subprocess.DEVNULL).returncode
    if rc not in ((0, 1) if "edit-contacts" in args else (0,)):
        raise SystemExit(f"jaxcontact {' '.join(args)}: exit status {rc}")
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clip", help="a BVH file (default: the held-out walk of the shared Bandai data)")
    ap.add_argument("--repeats", type=int, default=1, help="fresh-cache repetitions (the median is shown)")
    args = ap.parse_args()
    from jaxcontact.datasets import mocap_dir

    clip = Path(args.clip) if args.clip else mocap_dir() / DEFAULT
    if not clip.is_file():
        sys.exit(f"{clip}: not found (pass --clip or set JAXCONTACT_MOCAP)")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        commands = {
            "project": ["project", str(clip), "-o", f"{tmp}/p.bvh"],
            "sample -n 3": ["sample", "--hip-from", str(clip), "-n", "3", "--out", f"{tmp}/s"],
            "contacts --predict": ["contacts", str(clip), "--predict", "--json"],
            "edit-contacts --add-steps 1": ["edit-contacts", str(clip), "--add-steps", "1", "-o", f"{tmp}/e.bvh"],
            "edit-contacts --add-steps 1 --objective feet": ["edit-contacts", str(clip), "--add-steps", "1", "--objective",
                                                             "feet", "-o", f"{tmp}/f.bvh"],
        }
        for name, cmd in commands.items():
            firsts, seconds = [], []
            for r in range(args.repeats):
                env = {**os.environ, "JAXCONTACT_COMPILATION_CACHE": f"{tmp}/xla-{name}-{r}"}
                firsts.append(timed(cmd, env))
                seconds.append(timed(cmd, env))
            med = lambda xs: sorted(xs)[len(xs) // 2]  # noqa: E731
            off = timed(["--no-compile-cache", *cmd], dict(os.environ))
            rows.append((name, med(firsts), med(seconds), off))
    print(f"clip: {clip.name}")
    print("| command | first call (empty cache) | second call | second, cache off |")
    print("|---|---|---|---|")
    for name, a, b, c in rows:
        print(f"| `{name}` | {a:.1f} s | {b:.1f} s | {c:.1f} s |")


if __name__ == "__main__":
    main()

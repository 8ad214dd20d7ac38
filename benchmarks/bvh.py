"""BVH reading speed: every bundled clip parsed repeatedly, and as many truncated copies (each an error
with its line number), CPU, one process.

    python benchmarks/bvh.py [--repeats 20]

The fuzz test (tests/io/test_bvh_fuzz.py) checks 6,000 mutated files for clear errors; its speed is here.
"""

import argparse
import gzip
import time
from pathlib import Path

from jaxcontact import BvhError, parse_bvh
from jaxcontact.representation.clip import encode_motion  # noqa: F401  (import cost paid before timing)

CLIPS = Path(__file__).resolve().parents[1] / "jaxcontact" / "data" / "clips"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()
    texts = []
    for p in sorted(CLIPS.iterdir()):
        if p.name.endswith((".bvh", ".bvh.gz")):
            data = p.read_bytes()
            texts.append(gzip.decompress(data).decode() if p.name.endswith(".gz") else data.decode())
    frames = sum(int(t.split("Frames:")[1].split()[0]) for t in texts)
    t0 = time.perf_counter()
    for _ in range(args.repeats):
        for t in texts:
            parse_bvh(t)
    good = time.perf_counter() - t0
    t0 = time.perf_counter()
    errors = 0
    for _ in range(args.repeats):
        for t in texts:
            try:
                parse_bvh(t[: len(t) // 2 + 7])
            except BvhError:
                errors += 1
    bad = time.perf_counter() - t0
    n = args.repeats * len(texts)
    print(f"| files | frames each pass | valid: ms / file | frames / s | truncated: ms / file (errors {errors}/{n}) |")
    print("|---|---|---|---|---|")
    print(f"| {len(texts)} | {frames} | {1e3 * good / n:.1f} | {args.repeats * frames / good:,.0f} | {1e3 * bad / n:.1f} |")


if __name__ == "__main__":
    main()

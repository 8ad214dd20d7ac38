"""``jaxcontact demo``: runs :func:`jaxcontact.demo.run_demo` and says where it wrote what."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from . import UsageError

__all__ = ["cmd_demo"]


def cmd_demo(args) -> int:
    from ..demo import run_demo

    if args.every < 1:
        raise UsageError(f"--every must be at least 1, got {args.every}")
    if args.seconds <= 0:
        raise UsageError(f"--seconds must be positive, got {args.seconds}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out {out}: exists and is not a folder")
    t0 = time.perf_counter()

    def progress(msg):
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    manifest = run_demo(out, seconds=args.seconds, every=args.every, progress=progress)
    print(f"{len(manifest['items'])} results in {out}/ (bvh/, gif/, film strips, timeline.png) in "
          f"{time.perf_counter() - t0:.0f} s")
    print(f"open {out / manifest['index']} in a browser")
    return 0

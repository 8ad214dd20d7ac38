"""The on-disk dataset cache: one folder per (input files, configuration) hash, written atomically."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["CACHE_VERSION", "cache_dir", "cache_key", "save_cached", "load_cached", "is_cached"]

CACHE_VERSION = "1"


def cache_dir() -> Path:
    """``$JAXCONTACT_CACHE``, else ``$XDG_CACHE_HOME/jaxcontact``, else ``~/.cache/jaxcontact``."""
    if os.environ.get("JAXCONTACT_CACHE"):
        return Path(os.environ["JAXCONTACT_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "jaxcontact"


def cache_key(sources, config, extra=()) -> str:
    """A hash of the clip files (path, size, modification time, frame range, labels), the configuration
    and ``extra``: any change to an input file gives a new key."""
    h = hashlib.sha256()
    h.update(f"v{CACHE_VERSION}".encode())
    h.update(json.dumps(dataclasses.asdict(config), sort_keys=True).encode())
    for s in sources:
        st = os.stat(s.path)
        h.update(json.dumps([os.path.abspath(s.path), st.st_size, st.st_mtime_ns, s.start, s.stop,
                             s.style, s.content, s.take]).encode())
    for e in extra:
        h.update(str(e).encode())
    return h.hexdigest()[:24]


def save_cached(root: Path, arrays: dict, meta: dict) -> None:
    """Write ``arrays`` (``name.npy`` each) and ``meta.json`` into a temporary folder beside ``root`` and
    rename it to ``root``; when another process finished first, theirs is kept."""
    root = Path(root)
    root.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{root.name}.", dir=root.parent))
    try:
        for name, a in arrays.items():
            np.save(tmp / f"{name}.npy", a)
        (tmp / "meta.json").write_text(json.dumps({"version": CACHE_VERSION, **meta}))
        try:
            os.replace(tmp, root)
        except OSError:  # another process finished first: keep theirs
            shutil.rmtree(tmp, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def load_cached(root: Path, names) -> tuple[dict, dict]:
    """``(arrays, meta)`` of a cache folder (arrays memory-mapped, read-only)."""
    root = Path(root)
    meta = json.loads((root / "meta.json").read_text())
    return {name: np.load(root / f"{name}.npy", mmap_mode="r") for name in names}, meta


def is_cached(root: Path) -> bool:
    return (Path(root) / "meta.json").is_file()

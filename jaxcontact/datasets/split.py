"""The held-out split: by take, stratified by (dataset, style, content), seeded."""

from __future__ import annotations

import math

import numpy as np

from .sources import ClipSource

__all__ = ["split_by_take", "split_flag", "SPLITS"]

SPLITS = {"train": 0, "test": 1, "val": 2}


def split_by_take(sources: list[ClipSource], test_fraction: float = 0.1, seed: int = 0) -> np.ndarray:
    """``(C,)`` array, 1 for the held-out takes. Stratified by (style, content): every group gives
    ``test_fraction`` of its takes, the rounding remainders go to the groups with the largest
    fractional parts (seeded tie-break), and no group gives all of its takes."""
    rng = np.random.default_rng(seed)
    groups: dict = {}
    for i, s in enumerate(sources):
        groups.setdefault((s.dataset, s.style, s.content), []).append(i)
    keys = sorted(groups)
    want = {k: test_fraction * len(groups[k]) for k in keys}
    n_test = {k: int(math.floor(want[k])) for k in keys}
    remaining = int(round(test_fraction * len(sources))) - sum(n_test.values())
    order = sorted(keys, key=lambda k: (-(want[k] - n_test[k]), rng.random()))
    for k in order:
        if remaining <= 0:
            break
        if n_test[k] + 1 < len(groups[k]) and want[k] - n_test[k] > 0:
            n_test[k] += 1
            remaining -= 1
    test = np.zeros(len(sources), np.int8)
    for k in keys:
        members = sorted(groups[k], key=lambda i: sources[i].take)
        pick = rng.permutation(len(members))[: min(n_test[k], len(members) - 1)]
        test[[members[p] for p in pick]] = 1
    return test


def split_flag(split: str) -> int:
    """The per-clip flag of a split name (``train`` 0, ``test`` 1, ``val`` 2)."""
    if split not in SPLITS:
        raise ValueError(f"split must be one of {sorted(SPLITS)} or 'all', got {split!r}")
    return SPLITS[split]

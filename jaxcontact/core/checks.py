"""Checks of the counts that configurations and functions take (steps, frames, samples)."""

from __future__ import annotations

import numpy as np

__all__ = ["check_count"]


def check_count(label: str, value, minimum: int = 1, *, what: str = "a whole number", none_ok: bool = False) -> None:
    """A ValueError ``"{label} must be {what} of at least {minimum}, got {value!r}"`` unless ``value`` is an
    integer (not a bool) of at least ``minimum``; ``none_ok``: None is allowed too (and named in the message)."""
    if none_ok and value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{label} must be {'None or ' if none_ok else ''}{what} of at least {minimum}, got {value!r}")

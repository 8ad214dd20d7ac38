"""Checks of the counts and numbers that configurations and functions take (steps, frames, samples,
factors), and JSON-ready values (``null`` for a non-finite number, never ``NaN``)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_count", "check_number", "json_safe", "shown"]


def shown(value) -> str:
    """A value as a message shows it: numpy scalars and arrays as plain Python values (``1.5``, not
    ``np.float32(1.5)``), strings quoted."""
    if isinstance(value, (np.generic, np.ndarray)):
        value = value.tolist()
    return repr(value)


def check_count(label: str, value, minimum: int = 1, *, what: str = "a whole number", none_ok: bool = False) -> None:
    """A ValueError ``"{label} must be {what} of at least {minimum}, got {value!r}"`` unless ``value`` is an
    integer (not a bool) of at least ``minimum``; ``none_ok``: None is allowed too (and named in the message)."""
    if none_ok and value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{label} must be {'None or ' if none_ok else ''}{what} of at least {minimum}, got {shown(value)}")


def check_number(label: str, value, minimum: float = 0.0, *, above: bool = False, maximum: float | None = None) -> float:
    """``value`` as a float, or a ValueError naming ``label`` unless it is a finite real number (not a bool) of
    at least ``minimum`` (more than it, with ``above``) and at most ``maximum``."""
    ok = not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(value)
    ok = ok and (value > minimum if above else value >= minimum) and (maximum is None or value <= maximum)
    if not ok:
        rng = f"{'>' if above else '>='} {minimum:g}" + (f" and <= {maximum:g}" if maximum is not None else "")
        raise ValueError(f"{label} must be a finite number {rng}, got {shown(value)}")
    return float(value)


def check_choice(label: str, value, choices: tuple):
    """``value`` if it is one of ``choices``, else a ValueError naming ``label`` and the choices."""
    if value not in choices:
        raise ValueError(f"{label} must be one of {choices}, got {shown(value)}")
    return value


def json_safe(x):
    """``x`` with numpy scalars and arrays made plain and non-finite floats made None (JSON's ``null``)."""
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_safe(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(float(x)) else None
    return x

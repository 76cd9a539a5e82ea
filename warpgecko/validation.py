"""Argument checks that name the parameter and its allowed range."""
from __future__ import annotations

import numpy as np


def finite(name: str, value) -> np.ndarray:
    """``value`` as a float array; ValueError if any entry is NaN or infinite."""
    a = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (no NaN or inf); got {value!r}")
    return a


def positive(name: str, value, unit: str = "") -> np.ndarray:
    """``value`` as a float array; ValueError unless every entry is finite and > 0."""
    a = finite(name, value)
    if not np.all(a > 0):
        raise ValueError(f"{name} must be > 0{(' ' + unit) if unit else ''}; got {value!r}")
    return a


def in_range(name: str, value, lo: float, hi: float, lo_open=True, hi_open=True) -> np.ndarray:
    """``value`` within (lo, hi) (open ends by default); ValueError naming the interval otherwise."""
    a = finite(name, value)
    ok_lo = a > lo if lo_open else a >= lo
    ok_hi = a < hi if hi_open else a <= hi
    if not np.all(ok_lo & ok_hi):
        interval = f"{'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}"
        raise ValueError(f"{name} must lie in {interval}; got {value!r}")
    return a


def positive_int(name: str, value, minimum: int = 1) -> int:
    if isinstance(value, bool) or int(value) != value or int(value) < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {value!r}")
    return int(value)


def choice(name: str, value, allowed) -> str:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {list(allowed)}; got {value!r}")
    return value

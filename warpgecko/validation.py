"""Argument checks that name the parameter and its allowed range. A scalar is checked with plain
float comparisons (a builder checks every element's section, so a batch of thousands of copies makes
hundreds of thousands of checks), an array elementwise."""
from __future__ import annotations

import math

import numpy as np


def finite(name: str, value) -> np.ndarray:
    """``value`` as a float array; ValueError if any entry is NaN or infinite."""
    a = np.asarray(value, dtype=float)
    if not (math.isfinite(a.item()) if a.ndim == 0 else np.all(np.isfinite(a))):
        raise ValueError(f"{name} must be finite (no NaN or inf); got {value!r}")
    return a


def positive(name: str, value, unit: str = "") -> np.ndarray:
    """``value`` as a float array; ValueError unless every entry is finite and > 0."""
    a = finite(name, value)
    if not (a.item() > 0 if a.ndim == 0 else np.all(a > 0)):
        raise ValueError(f"{name} must be > 0{(' ' + unit) if unit else ''}; got {value!r}")
    return a


def in_range(name: str, value, lo: float, hi: float, lo_open=True, hi_open=True) -> np.ndarray:
    """``value`` within (lo, hi) (open ends by default); ValueError naming the interval otherwise."""
    a = finite(name, value)
    v = a.item() if a.ndim == 0 else a
    ok = (v > lo if lo_open else v >= lo) & (v < hi if hi_open else v <= hi)
    if not (ok if a.ndim == 0 else np.all(ok)):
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

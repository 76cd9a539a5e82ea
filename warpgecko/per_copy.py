"""Per-copy reductions of host vectors whose entries belong to the copies of a batch.

``PerCopy(copy, n_copies)`` sorts the entries by copy once (stably; no sort where they already are,
as in a single copy) and reduces each copy's segment with ``reduceat`` (maxima, all, any): about
10x faster than ``np.maximum.at`` or a ``np.bincount`` of booleans over the same entries, which
Newton runs several times per iteration. Sums stay ``np.bincount``'s, in entry order (a
``reduceat`` sum is pairwise: its last bits differ, and with them Newton's line-search decisions
at round-off). The scene's per-copy round-off bounds use the same maxima. A copy without entries gets the reduction's empty value (0 for ``max``, the maxima
being of non-negative measures; 0 for ``sum``; True for ``all_finite``, False for ``any``).
"""
from __future__ import annotations

import numpy as np


class PerCopy:
    """Reductions per copy of vectors indexed like ``copy`` (each entry's copy, 0 .. n_copies - 1)."""

    def __init__(self, copy, n_copies: int):
        copy = self._copy = np.asarray(copy, dtype=np.int64)
        self.n_copies = int(n_copies)
        self.size = copy.size
        order = np.argsort(copy, kind="stable")
        self._order = None if np.array_equal(order, np.arange(copy.size)) else order
        sorted_copy = copy[order]
        self._present = np.unique(sorted_copy)  # the copies with at least one entry
        self._starts = np.searchsorted(sorted_copy, self._present)

    def _check(self, v) -> np.ndarray:
        v = np.asarray(v)
        if v.shape != (self.size,):
            raise ValueError(f"a per-copy reduction needs a vector of {self.size} entries, got shape {v.shape}")
        return v

    def _segments(self, ufunc, v, empty):
        v = self._check(v)
        out = np.full(self.n_copies, empty, dtype=np.result_type(v.dtype, type(empty)))
        if self.size:
            out[self._present] = ufunc.reduceat(v if self._order is None else v[self._order], self._starts)
        return out

    def max(self, v) -> np.ndarray:
        """max(0, the largest entry) per copy (v: non-negative measures)."""
        return np.maximum(self._segments(np.maximum, v, 0.0), 0.0)

    def sum(self, v) -> np.ndarray:
        """The sum of the entries per copy, in entry order."""
        return np.bincount(self._copy, weights=self._check(v), minlength=self.n_copies)

    def all_finite(self, v) -> np.ndarray:
        """Per copy: every entry is finite."""
        return self._segments(np.logical_and, np.isfinite(v), True)

    def any(self, v) -> np.ndarray:
        """Per copy: some entry of the boolean v is True."""
        return self._segments(np.logical_or, np.asarray(v, dtype=bool), False)

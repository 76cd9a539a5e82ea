"""The host's per-copy reductions (``warpgecko.per_copy``): Newton's, the linear solver's and the
scene's round-off bounds."""
import numpy as np
import pytest

from warpgecko.per_copy import PerCopy


def test_per_copy_reductions_equal_the_unbuffered_ufuncs():
    """``per_copy.PerCopy`` (segment reductions of a copy-sorted view) against np.maximum.at,
    np.bincount and np.logical_*.at on unsorted copies, one copy without entries, NaN and inf."""
    rng = np.random.default_rng(5)
    B, n = 5, 400
    copy = rng.choice([0, 1, 3, 4], size=n)  # copy 2 has no entries
    v = rng.lognormal(size=n)
    v[17], v[230] = np.nan, np.inf
    pc = PerCopy(copy, B)
    ref_max = np.zeros(B)
    with np.errstate(invalid="ignore"):
        np.maximum.at(ref_max, copy, v)
    np.testing.assert_array_equal(pc.max(v), ref_max)
    finite = np.isfinite(v)
    np.testing.assert_array_equal(pc.sum(np.where(finite, v, 0.0)),
                                  np.bincount(copy, weights=np.where(finite, v, 0.0), minlength=B))
    ref_all = np.ones(B, dtype=bool)
    np.logical_and.at(ref_all, copy, finite)
    np.testing.assert_array_equal(pc.all_finite(v), ref_all)
    big = v > 3.0
    ref_any = np.zeros(B, dtype=bool)
    np.logical_or.at(ref_any, copy, big)
    np.testing.assert_array_equal(pc.any(big), ref_any)
    with pytest.raises(ValueError, match="400 entries"):
        pc.max(v[:-1])

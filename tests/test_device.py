"""Host data into device buffers (``device.write_from_host``, ``device.host_rows``) and the host's
per-copy reductions (``solvers.per_copy``).

On the CPU ``write_from_host`` writes through a numpy view; on a GPU it hands ``host_rows`` to
``wp.array.assign``. The GPU branch's reshaping is checked here on the CPU: ``assign`` of
``host_rows`` must leave every kind of buffer Newton and the tree solver fill (vectors given as
rows or flat, quaternions, float64 and int32 scalars) exactly as the view path does.
"""
import numpy as np
import pytest
import warp as wp

from warpgecko.device import host_rows, write_from_host

N = 7


def _cases():
    rng = np.random.default_rng(3)
    return [
        ("vec3 rows", wp.vec3d, rng.normal(size=(N, 3))),
        ("vec3 flat", wp.vec3d, rng.normal(size=3 * N)),
        ("quat rows", wp.quatd, rng.normal(size=(N, 4))),
        ("float64", wp.float64, rng.normal(size=N)),
        ("int32 from bool", wp.int32, rng.normal(size=N) > 0.0),
    ]


@pytest.mark.parametrize("name,dtype,host", _cases(), ids=[c[0] for c in _cases()])
def test_the_gpu_branch_writes_what_the_cpu_view_writes(name, dtype, host):
    wp.init()
    by_view = wp.zeros(N, dtype=dtype, device="cpu")
    by_assign = wp.zeros(N, dtype=dtype, device="cpu")
    write_from_host(by_view, host)
    by_assign.assign(host_rows(by_assign, host))
    expected = np.asarray(host).reshape(by_view.numpy().shape)
    np.testing.assert_array_equal(by_view.numpy(), expected)
    np.testing.assert_array_equal(by_assign.numpy(), by_view.numpy())


def test_host_rows_refuses_data_of_another_size():
    wp.init()
    buf = wp.zeros(N, dtype=wp.vec3d, device="cpu")
    with pytest.raises(ValueError):
        host_rows(buf, np.zeros(3 * N + 1))


def test_per_copy_reductions_equal_the_unbuffered_ufuncs():
    """``solvers.per_copy.PerCopy`` (segment reductions of a copy-sorted view) against np.maximum.at,
    np.bincount and np.logical_*.at on unsorted copies, one copy without entries, NaN and inf."""
    from warpgecko.solvers.per_copy import PerCopy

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

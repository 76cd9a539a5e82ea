"""Host data into device buffers (``device.write_from_host``, ``device.host_rows``).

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


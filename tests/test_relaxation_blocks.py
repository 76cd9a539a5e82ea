"""The relaxation kernels' per-block reductions (kernels.relaxation: one atomic per block and copy
instead of one per DOF, for the GPU), run on the CPU with cooperative CPU blocks: whatever the
block size, whether a block holds part of one copy, straddles two or holds whole copies and the
node/frame boundary, every copy gets the same measures and sums as with one thread per block (the
CPU's default), up to the summation order; and where the solve runs some copies only (the others
held, their DOFs given no thread), the running copies get the slots of a solve of all copies."""
import numpy as np
import pytest
import warp as wp

from warpgecko.gecko.spatula import SpatulaParams, build_spatula
from warpgecko.solvers.relaxation import Relaxation

COARSE = SpatulaParams(n_pad=20, n_shaft=4)
VARIANTS = [COARSE, COARSE.with_(A_H=0.14), COARSE.with_(E=4.0, nu=0.3), COARSE.with_(alpha_sp_deg=45.0, h=12.0)]
NAMES = ("ke", "res", "disp", "aux0", "aux1", "aux2")


@pytest.fixture
def cpu_blocks():
    saved = wp.config.enable_cpu_blocks
    wp.config.enable_cpu_blocks = True
    yield
    wp.config.enable_cpu_blocks = saved


def _slots(method, block_dim, poison=None, copies=None):
    """The ring slots after the first loop body (4 iterations, slots 1-3 filled) of a solve of the
    batch (of its ``copies`` only: a boolean mask; default all)."""
    sp = build_spatula(VARIANTS, device="cpu")
    st = sp.scene.state()
    x = st.x.numpy()
    x += 0.01 * np.random.default_rng(5).standard_normal(x.shape)  # every DOF feels a force at once
    if poison is not None:
        sl = sp.model.copy_slices("node")[poison]
        x[sl.start + 1: sl.stop] = np.nan
    st.x.assign(x)
    ctl = sp.scene.control()
    ctl.set_displacement((0.0, 0.0, -9.0))
    r = Relaxation(sp.scene, method=method, tol=1e-7, chunk=4, max_recoveries=0)
    r.block_dim = block_dim
    seen = {}

    def grab(*_):
        if not seen:
            seen.update({n: getattr(r.slots, n).numpy().copy() for n in NAMES + ("bad",)})

    r.solve(st, ctl, progress=grab, max_iter=8, copies=copies)
    return seen


@pytest.mark.parametrize("method", ["kinetic", "viscous", "fire"])
def test_block_reductions_match_the_per_dof_accumulation(cpu_blocks, method):
    ref = _slots(method, 1)
    assert np.all(ref["res"][1:] > 0) and np.all(ref["disp"][1:] > 0)  # slot 0: cleared by the last iteration
    for bd in (7, 64):
        got = _slots(method, bd)
        for n in NAMES:
            np.testing.assert_allclose(got[n], ref[n], rtol=1e-9, atol=0, err_msg=f"{n}, block_dim {bd}")


def test_a_non_finite_copy_poisons_no_other_copy_of_its_blocks(cpu_blocks):
    ref = _slots("viscous", 1)
    got = _slots("viscous", 64, poison=1)  # copy 1 shares its blocks with copies 0 and 2
    assert got["bad"][1] == 1 and not got["bad"][[0, 2, 3]].any()
    for n in NAMES:
        np.testing.assert_allclose(got[n][:, [0, 2, 3]], ref[n][:, [0, 2, 3]], rtol=1e-9, atol=0, err_msg=n)


@pytest.mark.parametrize("block_dim", [1, 7, 64])
def test_held_copies_get_no_thread_and_change_no_running_copys_slots(cpu_blocks, block_dim):
    ref = _slots("viscous", 1)
    running = np.array([True, False, True, True])  # the running DOFs skip copy 1's: blocks join 0 and 2
    got = _slots("viscous", block_dim, copies=running)
    for n in NAMES:
        assert not got[n][:, 1].any(), n  # the held copy has no thread: nothing reaches its slots
        np.testing.assert_allclose(got[n][:, running], ref[n][:, running], rtol=1e-9 if block_dim > 1 else 0,
                                   atol=0, err_msg=f"{n}, block_dim {block_dim}")

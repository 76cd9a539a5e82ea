"""Batches of differing spatulas (issue 11): per-copy parameters, per-copy solvers (a copy that
fails is reported and leaves the others bit-identical) and the pull-off in lockstep."""
import numpy as np
import pytest

from warpgecko.gecko.spatula import SpatulaParams, build_spatula
from warpgecko.solvers.newton import Newton
from warpgecko.solvers.relaxation import Relaxation
from warpgecko.solvers.route import solver_route

COARSE = SpatulaParams(n_pad=20, n_shaft=4)
VARIANTS = [COARSE, COARSE.with_(A_H=0.14), COARSE.with_(E=4.0, nu=0.3), COARSE.with_(alpha_sp_deg=45.0, h=12.0)]
Z = -9.0  # nm: the clamp lowered until the pads feel the substrate (initial gap 10 nm)


def _solve(params, solver_of, poison=None, z=Z):
    """Solve ``params`` (one batch) at clamp displacement z from the reference state; ``poison``:
    a copy whose start is made non-finite. Returns the result and the batch."""
    sp = build_spatula(params, device="cpu")
    st = sp.scene.state()
    if poison is not None:
        x, sl = st.x.numpy(), sp.model.copy_slices("node")[poison]
        x[sl.start + 1: sl.stop] = np.nan
        st.x.assign(x)
    ctl = sp.scene.control()
    ctl.set_displacement((0.0, 0.0, z))
    return solver_of(sp.scene).solve(st, ctl), sp


def _copy(res, sp, c):
    sl_n, sl_f = sp.model.copy_slices("node")[c], sp.model.copy_slices("frame")[c]
    return res.state.positions()[sl_n], res.state.rotations()[sl_f]


def test_per_copy_parameters_reach_the_model_and_the_adhesion():
    sp = build_spatula(VARIANTS, device="cpu")
    a = sp.adhesion.params.a.numpy().reshape(4, -1)
    assert a[1, 0] == pytest.approx(a[0, 0] * 0.14 / 0.1) and np.all(a[2] == a[0])
    assert np.all(sp.adhesion.params.h.numpy().reshape(4, -1)[3] == 12.0)
    Cs = sp.model.host["edge_Cs"].reshape(4, -1, 3)
    assert Cs[2, 0, 2] == pytest.approx(2.0 * Cs[0, 0, 2])  # EA doubles with E
    assert sp.clamp_heights0[3] < sp.clamp_heights0[0]  # 45 degrees: a lower clamp
    with pytest.raises(ValueError, match="n_pad"):
        build_spatula([COARSE, COARSE.with_(n_pad=30)], device="cpu")
    with pytest.raises(ValueError, match="A_H"):
        build_spatula([COARSE, COARSE.with_(A_H=-1.0)], device="cpu")


@pytest.mark.parametrize("solver_of, z", [
    (lambda sc: Newton(sc), -2.0),  # the pads 8 nm above the substrate: Newton alone converges
    (lambda sc: Relaxation(sc, tol=1e-7, max_recoveries=1), -2.0),
    (lambda sc: solver_route(sc, newton_first=25), Z),  # Newton fails (a jump to contact): relaxation, Newton
], ids=["newton", "relaxation", "route"])
def test_each_copy_equals_its_single_solve_and_a_failing_copy_poisons_none(solver_of, z):
    batch, sp = _solve(VARIANTS, solver_of, z=z)
    assert batch.converged and batch.copy_converged.all()
    for c, p in enumerate(VARIANTS):
        single, sp1 = _solve([p], solver_of, z=z)
        assert single.converged
        x1, q1 = _copy(single, sp1, 0)
        xb, qb = _copy(batch, sp, c)
        assert np.array_equal(x1, xb) and np.array_equal(q1, qb), f"copy {c} differs from its single solve"
        assert batch.copy_iterations[c] == single.copy_iterations[0]
    # a copy whose start is not finite fails with its reason; the others are bit-identical
    bad, spb = _solve(VARIANTS[:2] + [COARSE] + VARIANTS[2:], solver_of, poison=2, z=z)
    assert not bad.converged and not bad.copy_converged[2] and bad.copy_converged[[0, 1, 3, 4]].all()
    assert "non-finite" in bad.copy_reason[2] and "copy 2" in bad.message
    for c, cb in zip(range(4), (0, 1, 3, 4)):
        assert all(np.array_equal(a, b) for a, b in zip(_copy(batch, sp, c), _copy(bad, spb, cb)))


def test_route_with_copies_mask_leaves_the_others_alone():
    sp = build_spatula(VARIANTS[:2], device="cpu")
    st, ctl = sp.scene.state(), sp.scene.control()
    ctl.set_displacement((0.0, 0.0, Z))
    res = solver_route(sp.scene, newton_first=25).solve(st, ctl, copies=np.array([False, True]))
    assert res.converged and list(res.copy_converged) == [False, True]
    assert "not solved" in res.copy_reason[0]
    assert np.array_equal(res.state.positions()[sp.model.copy_slices("node")[0]],
                          st.positions()[sp.model.copy_slices("node")[0]])


def test_run_batch_refuses_bad_settings_before_any_work():
    from warpgecko.gecko.spatula_batch import run_batch

    with pytest.raises(ValueError, match="unknown spatula setting"):
        run_batch([COARSE], n_elements=3)
    with pytest.raises(ValueError, match="du"):
        run_batch([COARSE], du=-1.0)
    with pytest.raises(ValueError, match="accuracy"):
        run_batch([COARSE], accuracy="rough")
    with pytest.raises(ValueError, match="SpatulaParams"):
        run_batch([])


@pytest.mark.parametrize("route", ["relax", "explicit", "implicit"])
def test_a_per_copy_stop_ends_only_its_copy(route):
    """``stop(state)`` gives one reason per copy: the copy it stops ends unconverged with that
    reason (through the route without Newton), the others converge bit-identically to the solve
    without a stop -- on the route with the implicit relaxation too, which runs on the copies
    ``stop_copies`` leaves out as it would without the stop."""
    def solver_of(sc):
        if route == "relax":
            return Relaxation(sc, tol=1e-7, max_recoveries=1)
        return solver_route(sc, newton_first=0, implicit_steps=400 if route == "implicit" else 0)

    free, sp = _solve(VARIANTS[:3], solver_of, z=-2.0)
    x0 = sp.scene.state().positions()
    sl = sp.model.copy_slices("node")[1]

    def stop(state):
        moved = float(np.abs(state.positions()[sl] - x0[sl]).max())
        return ["", "copy 1 moved" if moved > 1e-3 else "", ""]

    st, ctl = sp.scene.state(), sp.scene.control()
    ctl.set_displacement((0.0, 0.0, -2.0))
    only = {"stop_copies": np.array([False, True, False])} if route == "implicit" else {}
    res = solver_of(sp.scene).solve(st, ctl, stop=stop, **only)
    assert list(res.copy_converged) == [True, False, True] and res.copy_reason[1] == "copy 1 moved"
    if route == "implicit":
        assert res.copy_method == free.copy_method[:1] + ["relax-viscous"] + free.copy_method[2:]
        assert free.copy_method[0] == "implicit+newton"
    else:
        assert res.copy_iterations[1] < free.copy_iterations[1]
    for c in (0, 2):
        assert all(np.array_equal(a, b) for a, b in zip(_copy(res, sp, c), _copy(free, sp, c)))


@pytest.mark.parametrize("newton_first", [0, 25])
def test_newton_only_copies_are_not_relaxed(newton_first):
    """``newton_only`` (a bisection midpoint of the Newton route): at Z Newton alone cannot reach
    the pads' first touch, so the copy it marks ends unconverged with Newton's reason and no
    relaxation ran (method 'newton'); the other copy takes the whole route as without the mask,
    bit for bit. Also where the route does not try Newton first (``newton_first`` 0)."""
    sp = build_spatula(VARIANTS[:2], device="cpu")
    st, ctl = sp.scene.state(), sp.scene.control()
    ctl.set_displacement((0.0, 0.0, Z))
    route = solver_route(sp.scene, newton_first=newton_first)
    free = route.solve(st, ctl)
    res = route.solve(st, ctl, newton_only=np.array([True, False]))
    assert list(res.copy_converged) == [False, True] and res.copy_method[0] == "newton"
    assert res.copy_iterations[0] <= (newton_first or route.newton.max_iter) and "relax" not in res.copy_reason[0]
    assert "relax" in res.copy_method[1] and res.copy_method[1] == free.copy_method[1]
    assert all(np.array_equal(a, b) for a, b in zip(_copy(res, sp, 1), _copy(free, sp, 1)))


@pytest.mark.parametrize("n", [1, 3])
def test_copies_move_in_and_out_of_a_batch_state_as_independent_host_states(n):
    """``_Batch.split`` gives each copy its own state in host memory (later changes of the batch
    state do not reach it), and ``assemble`` writes the copies given into a batch state and keeps
    the part of a copy given as None."""
    from warpgecko.gecko.spatula_pulloff import _Batch

    sp = build_spatula(VARIANTS[:n], device="cpu")
    batch, work = _Batch(sp.model), sp.scene.state()
    rng = np.random.default_rng(5)
    work.x.assign(work.x.numpy() + rng.normal(size=(sp.model.n_nodes, 3)))
    x_before = work.positions()
    parts = batch.split(work, range(n))
    assert all(parts[c].x.device.is_cpu for c in range(n))
    work.x.assign(work.x.numpy() + 1.0)  # the batch state moves on; the parts must not
    nodes = sp.model.copy_slices("node")
    for c in range(n):
        np.testing.assert_array_equal(parts[c].positions(), x_before[nodes[c]])
    into = sp.scene.state()
    kept = into.positions()
    batch.assemble([parts[c] if c != n - 1 or n == 1 else None for c in range(n)], into)
    for c in range(n):
        np.testing.assert_array_equal(into.positions()[nodes[c]],
                                      x_before[nodes[c]] if c != n - 1 or n == 1 else kept[nodes[c]])


def test_a_round_of_predictions_is_each_copy_alone_bit_for_bit():
    """``_Batch.assemble`` evaluates a round's ``Prediction``s together (their exactness:
    tests/test_spatula.py): each copy's guess equals, bit for bit, that prediction assembled alone
    (a one-copy batch), whatever the other copies hold (a secant, a quadratic, a plain state,
    None, which keeps its part); the velocities are the last state's."""
    from warpgecko import so3
    from warpgecko.gecko.spatula_pulloff import Prediction, _Batch

    sp1 = build_spatula(COARSE, device="cpu")
    spB = build_spatula([COARSE] * 5, device="cpu")
    ref = sp1.scene.state()
    x0, q0 = ref.positions(), ref.rotations()
    rng = np.random.default_rng(11)

    def state():
        st = sp1.scene.state()
        st.x.assign(x0 + rng.normal(size=x0.shape))
        st.q.assign(so3.quat_mul(so3.quat_from_rotvec(0.3 * rng.normal(size=(len(q0), 3))), q0))
        st.v.assign(rng.normal(size=x0.shape))
        return st

    quadratic = (0.5, -1.5, 2.0)
    guesses = [Prediction(quadratic, (state(), state(), state())), Prediction((-1.0, 2.0), (state(), state())),
               Prediction(quadratic, (state(), state(), state())), state(), None]
    into = spB.scene.state()
    kept = into.positions()
    _Batch(spB.model).assemble(guesses, into)
    nodes, frames = spB.model.copy_slices("node"), spB.model.copy_slices("frame")
    for c, g in enumerate(guesses[:4]):
        alone = sp1.scene.state()
        _Batch(sp1.model).assemble([g], alone)
        np.testing.assert_array_equal(into.positions()[nodes[c]], alone.positions())
        np.testing.assert_array_equal(into.rotations()[frames[c]], alone.rotations())
        last = g.states[-1] if isinstance(g, Prediction) else g
        np.testing.assert_array_equal(into.v.numpy()[nodes[c]], last.v.numpy())
        assert c == 3 or not np.array_equal(alone.positions(), last.positions())  # a prediction moved it
    np.testing.assert_array_equal(into.positions()[nodes[4]], kept[nodes[4]])


def test_assign_copies_takes_the_flagged_copies_bit_for_bit_and_leaves_the_others():
    """``State.assign_copies`` (on the device, ``kernels.copies``): every field of the flagged
    copies equals the source's exactly, every entry of the others keeps its own value."""
    sp = build_spatula(VARIANTS, device="cpu")
    m, rng = sp.model, np.random.default_rng(3)
    dst, src = sp.scene.state(), sp.scene.state()
    for st in (dst, src):
        for a in (st.x, st.v, st.q, st.w):
            a.assign(rng.standard_normal((a.shape[0], a.dtype._length_)))
    before = {k: getattr(dst, k).numpy().copy() for k in "xvqw"}
    flagged = np.array([False, True, False, True])
    dst.assign_copies(src, m, flagged)
    for k, kind in (("x", "node"), ("v", "node"), ("q", "frame"), ("w", "frame")):
        got, new = getattr(dst, k).numpy(), getattr(src, k).numpy()
        for c, sl in enumerate(m.copy_slices(kind)):
            np.testing.assert_array_equal(got[sl], (new if flagged[c] else before[k])[sl], err_msg=f"{k}, copy {c}")

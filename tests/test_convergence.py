"""Trustworthy convergence (issue 13): on stiff, slender and mixed-stiffness rods, with the default
settings, "converged" means close to the discrete equilibrium.

Hard cases (``warpgecko.verification``): mixed stiffness (E x 1e6 on one half, the soft half at
the root or at the tip), slender (L/r = 1e4), nearly inextensible (EA L^2/EI = 1e6) and curved (a
quarter circle loaded out of its plane) large-deflection cantilevers.
Every route with its defaults -- Newton through ``follow`` (10 load steps), the Newton route
``RelaxThenNewton.on`` and ``Relaxation`` in one step -- either converges, with a tip error against
a fine-mesh Newton reference that falls at second order over three meshes, or (relaxation alone,
where the explicit scheme needs millions of iterations) says so within a bounded number of chunks.
"""
from pathlib import Path

import numpy as np
import pytest

from warpgecko import Newton, Relaxation, RelaxThenNewton
from warpgecko.protocol import follow
from warpgecko.solvers.route import solver_route
from warpgecko.verification import CASES, L, bend45, curved, default_routes, diameter_for_ratio, mixed, straight

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def references():
    """Tip position of the fine-mesh Newton solution of every case."""
    out = {}
    for name, (build, _, n_ref) in CASES.items():
        scene, t = build(n_ref)
        res = Newton(scene).solve(scene.model.state(), scene.model.control()).require()
        out[name] = res.state.positions()[t]
    return out


def second_order(errors):
    rates = np.log2(np.asarray(errors[:-1]) / np.asarray(errors[1:]))
    return bool(np.all((rates > 1.8) & (rates < 2.3))), rates


@pytest.mark.parametrize("route", ["newton", "route", "relax"])
@pytest.mark.parametrize("case", list(CASES))
def test_every_default_route_converges_at_second_order_or_says_why_not(case, route, references):
    build, meshes, _ = CASES[case]
    errors = []
    for n in meshes:
        scene, t = build(n)
        res = default_routes(scene)[route]()
        if route == "relax" and not res.converged:
            # the explicit scheme is too slow here: it says so, early, with the reason, and never
            # offers the state as an equilibrium
            assert "too slow" in res.message or "stagnated" in res.message, res.message
            assert len(res.history) <= 400  # bounded chunks: no thrash
            with pytest.raises(Exception, match="did not converge"):
                res.require()
            return
        assert res.converged, res.message
        checked = Newton(scene).error_estimate(res.state, scene.model.control())
        assert checked.max() <= 1e-6  # far below the discretization error of every mesh here
        errors.append(np.linalg.norm(res.state.positions()[t] - references[case]) / L)
    ok, rates = second_order(errors)
    assert ok, (errors, rates)


@pytest.mark.parametrize("ratio", [1.0, 1e2, 1e4, 1e6, 1e8])
@pytest.mark.parametrize("geometry", ["straight", "curved"])
def test_newton_converges_in_one_step_from_EA_L2_over_EI_1_to_1e8(geometry, ratio):
    """The full load from the unloaded rod, one Newton solve with the defaults: large deflection
    (straight: P L^2/EI = 5; curved: out of plane, P L^2/EI = 10), with the stretch that a full
    step's rotation would put into a nearly inextensible edge kept out by the tree update."""
    d = diameter_for_ratio(ratio)
    scene, t = straight(20, d=d) if geometry == "straight" else curved(20, load=10.0, d=d)
    m = scene.model
    res = Newton(scene).solve(m.state(), m.control())
    assert res.converged, res.message
    assert res.iterations <= 15
    assert res.error_estimate.max() <= res.tolerances.displacement
    # the same equilibrium through 10 load steps
    path = follow(Newton(scene), m.state(), m.control(), np.linspace(0.1, 1.0, 10))[-1].result
    assert np.abs(path.state.positions() - res.state.positions()).max() <= 1e-9 * L
    moved = np.abs(res.state.positions() - m.host["node_X0"]).max()
    assert moved > 0.3 * L


@pytest.mark.parametrize("case", list(CASES))
def test_newton_correction_bounds_the_distance_to_the_discrete_equilibrium(case):
    """At a converged Newton state the distance to the limit of further iterations is within the
    displacement tolerance (the issue's mixed case returned 'converged' 9 % of L away)."""
    scene, t = CASES[case][0](40)
    m = scene.model
    res = Newton(scene).solve(m.state(), m.control()).require()
    more = Newton(scene, max_iter=8, disp_tol=1.0)
    x = res.state
    for _ in range(3):  # plain further Newton corrections, with no stopping rule of their own
        x = more.solve(x, m.control(), max_iter=1).state
    assert np.abs(x.positions() - res.state.positions()).max() <= res.tolerances.displacement * L


@pytest.mark.parametrize("build", [lambda: mixed(20, False), lambda: straight(20), lambda: curved(20)],
                         ids=["mixed-stiff-root", "straight", "curved"])
@pytest.mark.parametrize("method", ["viscous", "kinetic", "fire"])
def test_relaxation_and_newton_agree_and_the_checks_agree(build, method):
    """Relaxation (defaults) lands within its error estimate of Newton's equilibrium; the host's
    check on the returned state and the in-loop check agree (few chunks, no restarts)."""
    scene, t = build()
    m = scene.model
    ref = Newton(scene).solve(m.state(), m.control()).require()
    res = Relaxation(scene, method=method).solve(m.state(), m.control())
    assert res.converged, res.message
    assert np.all(res.tolerances.met(res.residual, res.displacement_residual))
    assert len(res.history) <= 12
    est = Newton(scene).error_estimate(res.state, m.control()).max()
    dist = np.abs(res.state.positions() - ref.state.positions()).max() / L
    assert dist <= 2.0 * est + 1e-14 and est <= 1e-6


def test_default_tolerances_are_reachable_and_reported():
    """Scenes whose round-off floor exceeds the default force tolerance: every default route picks a
    reachable one and reports it (the issue: they raised); an explicit unreachable one still raises."""
    scene, _ = mixed(40, True)
    floor = scene.roundoff_floor()
    assert floor > 1e-8  # the stiff half's round-off is above the relaxation's default
    relax, newton, route = Relaxation(scene), Newton(scene), RelaxThenNewton.on(scene)
    for tol in (relax.tolerances, newton.tolerances, route.tolerances["relaxation"], route.tolerances["newton"]):
        assert tol.force >= 2.0 * floor and tol.displacement >= 2.0 * scene.displacement_floor()
    assert scene.displacement_floor() < 1e-14  # a stiffness contrast does not raise the displacement floor
    res = route.solve(scene.model.state(), scene.model.control())
    assert res.converged and res.tolerances is not None
    with pytest.raises(ValueError, match="round-off floor"):
        Relaxation(scene, tol=1e-8)
    with pytest.raises(ValueError, match="disp_tol"):
        Newton(scene, disp_tol=1e-17)


def test_stagnation_ends_the_solve_with_a_reason():
    """A tolerance just above the round-off floor that the relaxation cannot resolve: it stops
    within a bounded number of chunks, not converged, saying why (the issue's thrash: thousands of
    4-8 iteration chunks for a residual of 1.11e-7 against 1e-7)."""
    scene, _ = straight(20, d=diameter_for_ratio(1e6))
    res = Relaxation(scene, tol=2.5 * scene.roundoff_floor(), chunk=1000, window=6).solve(
        scene.model.state(), scene.model.control())
    if res.converged:
        pytest.skip("the relaxation happened to reach 2.5 x its force floor")
    assert "stagnated" in res.message or "too slow" in res.message, res.message
    assert len(res.history) <= 2 * 6 + 400


@pytest.mark.parametrize("soft_root", [True, False])
def test_default_route_solves_a_stiffness_jump_at_a_reachable_tolerance(soft_root):
    """E x 1e6 between the halves: the force measure's round-off floor (the stiff half's) is above
    the route's default tol 1e-6 (issue 12: ``solver_route`` refused the scene). The route raises
    it to a reachable one and says so; the displacement measure keeps the soft half balanced, so
    the state is within 1e-6 L of the discrete equilibrium."""
    scene, _ = mixed(40, soft_root)
    floor = scene.roundoff_floor()
    assert floor > 0.5e-6  # the default 1e-6 is out of reach
    routes = {}
    for solver in ("newton", "relax"):
        with pytest.warns(UserWarning, match="round-off floor"):
            routes[solver] = solver_route(scene, solver=solver)
    for tol in (routes["newton"].tolerances["relaxation"], routes["relax"].tolerances):
        assert 2.0 * floor <= tol.force <= 10.0 * floor
    m = scene.model
    res = routes["newton"].solve(m.state(), m.control())
    assert res.converged, res.message
    assert Newton(scene).error_estimate(res.state, m.control()).max() <= 1e-6


@pytest.mark.parametrize("n", [16, 32])
@pytest.mark.parametrize("method", ["viscous", "kinetic", "fire"])
def test_45_degree_bend_relaxes_to_the_newton_equilibrium(n, method):
    """The 45-degree bend (E = 1e7, unit square section, tip load 600 out of plane) at tol 1e-8,
    where issue 12 saw the relaxation hover at 1.08e-8 until the wall-clock cap: it converges
    within a few chunks, on Newton's equilibrium to its error estimate."""
    scene, t = bend45(n)
    m = scene.model
    ref = Newton(scene).solve(m.state(), m.control()).require()
    res = Relaxation(scene, method=method, tol=1e-8).solve(m.state(), m.control())
    assert res.converged, res.message
    assert len(res.history) <= 40
    est = Newton(scene).error_estimate(res.state, m.control()).max()
    dist = np.abs(res.state.positions() - ref.state.positions()).max() / (100.0 * np.pi / 4)
    assert dist <= 2.0 * est + 1e-14 and est <= 1e-6
    assert abs(ref.state.positions()[t][2] - 53.6) < 0.5  # Bathe-Bolourchi's tip: z about 53.4 of R = 100


def test_45_degree_bend_at_its_round_off_floor_stops_when_it_stagnates():
    """32 elements, tol 2.1 x the force floor: viscous relaxation hovers above it; the solve ends
    within a bounded number of chunks, not converged, with the reason -- or converges."""
    scene, _ = bend45(32)
    m = scene.model
    res = Relaxation(scene, tol=2.1 * scene.roundoff_floor(), disp_tol=1e-15).solve(m.state(), m.control())
    if res.converged:
        pytest.skip("the relaxation happened to reach 2.1 x its force floor")
    assert "stagnated" in res.message, res.message
    assert len(res.history) <= 200
    with pytest.raises(Exception, match="did not converge"):
        res.require()


def test_top_level_exports_the_effects():
    import warpgecko

    for name in ("PadAdhesion", "TipLawEffect", "Elasticity", "PointLoad", "PointMoment", "ViscousDrag", "Clamp"):
        assert name in warpgecko.__all__ and hasattr(warpgecko, name)


def test_load_steps_adapt():
    """A Newton with a small iteration budget cannot take the full load in one step: follow cuts the
    step, and after each success lets it grow again (doubling), reaching the target."""
    scene, _ = straight(20)
    m = scene.model
    steps = follow(Newton(scene, max_iter=4), m.state(), m.control(), [1.0], max_cuts=8)
    values = np.array([s.value for s in steps])
    increments = np.diff(np.concatenate([[0.0], values]))
    assert values[-1] == 1.0 and np.all(increments > 0) and len(values) > 1
    assert np.any(increments[1:] > increments[:-1] * 1.5)  # it grew again after a cut
    assert all(s.result.converged for s in steps)


def test_a_landing_far_above_the_best_residual_is_not_judged_too_slow():
    """A spatula's jump-to-contact on a coarse mesh (tests/test_spatula.py, the push back of the
    random study's variant): after a small residual at the fold's ghost, the pad zips at a steady
    pace with a smooth, level residual 1e6 times higher. That is a landing in progress, not a slow
    decay: no verdict while p stands more than TRANSIT above its best; a level or slowly falling p
    that is its own best is still too slow."""
    from warpgecko.solvers.relaxation import TRANSIT

    scene, _ = straight(20)
    relax = Relaxation(scene, chunk=4000, window=12)
    its = 4000 * np.arange(20)
    level = 3e7 * (1.0 + 0.05 * np.sin(its / 4000.0))
    landing = [(0, 100.0), (4000, 35.0)] + [(int(i), float(p)) for i, p in zip(its[2:], level[2:])]
    assert level.min() > TRANSIT * 35.0
    assert relax._gives_up(landing, 2_000_000) == ""
    assert "too slow" in relax._gives_up([(int(i), float(p)) for i, p in zip(its, level)], 2_000_000)
    decay = [(int(i), float(3e7 * np.exp(-1e-7 * i))) for i in its]
    assert "too slow" in relax._gives_up(decay, 2_000_000)


def test_a_jump_off_past_its_folds_ghost_is_not_judged_stagnated():
    """The marks of a GPU batch's relaxation (the bench's variant 40, B = 64, relaxation alone: the
    step past the jump-off, u = 186 nm; docs/benchmarks.md, 2026-12-25; the CPU's single run of
    the variant stopped there too): p fell to 4.3 at the ghost of the fold just passed, rose by
    four orders as the pad let go and the spatula sprang 56 nm, and was falling again when the old
    rule called it stagnated (no new best in 12 chunks, the best within STALL_RATIO). Stagnation is
    hovering within STALL_RATIO of the tolerances: that solve goes on; a hover still stops."""
    from warpgecko.solvers.relaxation import STALL_RATIO

    marks = [tuple(m) for m in np.load(DATA / "spatula_jump_start.npz")["marks"]]
    assert len(marks) == 21 and min(p for _, p in marks) <= STALL_RATIO < max(p for _, p in marks[-13:])
    scene, _ = straight(20)
    relax = Relaxation(scene, chunk=4000, window=12)
    assert relax._gives_up(marks, 2_000_000) == ""
    hover = [(0, 50.0), (4000, 1.1)] + [(4000 * i, 1.3 + 0.2 * (i % 2)) for i in range(2, 21)]
    assert "stagnated" in relax._gives_up(hover, 2_000_000)


def test_the_spatula_lands_past_the_jump_off_from_where_it_was_stopped():
    """The same solve from its captured start (variant 40's copy state and clamp displacement;
    fast preset, relaxation alone as the route builds it) on the CPU: it converges, on a state
    past the jump-off (some node moved > 20 nm) that Newton's error estimate confirms as an
    equilibrium. The old rule stopped it at 80 000 iterations, 55 nm into the jump."""
    from warpgecko.effects.adhesion import ATTRACTION
    from warpgecko.gecko.presets import spatula_settings
    from warpgecko.gecko.spatula import SpatulaParams, build_spatula
    from warpgecko.solvers.route import route_settings

    d = np.load(DATA / "spatula_jump_start.npz")
    settings = spatula_settings("fast", solver="relax")
    p = SpatulaParams(A_H=float(d["A_H"]), E=float(d["E"]), n_pad=settings["n_pad"], n_shaft=settings["n_shaft"])
    sp = build_spatula([p], device="cpu")
    relax = solver_route(sp.scene, **route_settings(settings))
    state, ctl = sp.scene.state(), sp.scene.control()
    state.x.assign(d["x"])
    state.q.assign(d["q"])
    ctl.set_displacement(d["u"][None, :])
    ctl.set_activation(ATTRACTION, float(d["attraction"]))
    res = relax.solve(state, ctl)
    assert res.converged, res.message
    assert np.abs(res.state.positions() - d["x"]).max() > 20.0
    assert Newton(sp.scene).error_estimate(res.state, ctl).max() <= 1e-6

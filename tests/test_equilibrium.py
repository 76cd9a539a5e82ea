"""Relaxation and Newton reach the same equilibria; closed-form solutions; mesh convergence."""
import numpy as np
import pytest

from helpers import branched_scene
from warpgecko import Material, Newton, Relaxation, RelaxThenNewton, Section
from warpgecko.cantilever import cantilever
from warpgecko.protocol import follow

EI = 2.0 * np.pi * 100.0**4 / 64.0  # default cantilever section, nN nm^2


def newton_path(scene, n_steps):
    m = scene.model
    steps = follow(Newton(scene), m.state(), m.control(), np.linspace(1.0 / n_steps, 1.0, n_steps))
    assert all(s.result.converged for s in steps)
    return steps[-1].result


@pytest.mark.parametrize("method", ["kinetic", "viscous", "fire"])
def test_cantilever_large_tip_load_relaxation_matches_newton(method):
    """P L^2/EI = 5 (tip deflection ~0.7 L): every relaxation variant lands on Newton's equilibrium."""
    L = 1000.0
    c = cantilever(30, length=L, tip_force=(0.0, 0.0, -5.0 * EI / L**2))
    ref = newton_path(c.scene, 5)
    tip = ref.state.positions()[c.tip_nodes[0]]
    assert tip[2] < -0.6 * L  # genuinely large deflection
    m = c.model
    r = Relaxation(c.scene, method=method, tol=1e-10).solve(m.state(), m.control())
    assert r.converged and r.max_residual <= 1e-10
    assert np.abs(r.state.positions() - ref.state.positions()).max() <= 1e-6 * L


def test_branched_tree_relaxation_matches_newton():
    scene, leaves, junctions = branched_scene(load=(5.0, 0.0, 2.0))
    ref = newton_path(scene, 4)
    m = scene.model
    moved = np.abs(ref.state.positions() - m.host["node_X0"]).max()
    assert moved > 100.0  # large deformation of the tree
    r = Relaxation(scene, tol=1e-10).solve(m.state(), m.control())
    assert r.converged
    assert np.abs(r.state.positions() - ref.state.positions()).max() <= 1e-6 * 3 * 400.0


@pytest.mark.parametrize("route", [False, True])
def test_a_callers_stop_ends_the_relaxation_unconverged_with_its_reason(route):
    """``stop(state)`` is asked after every unconverged chunk; its reason ends the solve there (also
    through the Newton route), and without it the same solve converges."""
    L = 1000.0
    c = cantilever(30, length=L, tip_force=(0.0, 0.0, -5.0 * EI / L**2))
    m = c.model
    x0 = m.state().positions()
    seen = []

    def stop(state):
        seen.append(float(np.abs(state.positions() - x0).max()))
        return ["moved more than 0.1 L" if seen[-1] > 0.1 * L else ""]  # one reason per copy

    relax = Relaxation(c.scene, chunk=200)
    solver = RelaxThenNewton(Relaxation(c.scene, tol=1e-4, disp_tol=1e-4, chunk=200), Newton(c.scene), relax) \
        if route else relax
    res = solver.solve(m.state(), m.control(), stop=stop)
    assert not res.converged and res.message == "moved more than 0.1 L"
    assert seen[-1] > 0.1 * L and all(d <= 0.1 * L for d in seen[:-1 - route])
    assert solver.solve(m.state(), m.control()).converged


def test_newton_route_newton_first_and_fallback_reach_the_same_equilibrium():
    """The Newton route with Newton tried first: a small load step is Newton's alone; the full
    load from the straight rod is beyond a 3-iteration budget, so the relaxation takes it to the
    equilibrium of Newton's load path."""
    L = 1000.0
    c = cantilever(30, length=L, tip_force=(0.0, 0.0, -5.0 * EI / L**2))
    ref = newton_path(c.scene, 5)
    m = c.model
    with pytest.raises(ValueError, match="newton_first"):
        RelaxThenNewton.on(c.scene, tol=1e-9, newton_first=-1)
    route = RelaxThenNewton.on(c.scene, tol=1e-9, newton_first=3)
    cold = route.solve(m.state(), m.control())
    assert cold.converged and cold.method.startswith("relax")  # 3 Newton iterations were not enough
    assert np.abs(cold.state.positions() - ref.state.positions()).max() <= 1e-6 * L
    ctl = m.control()
    ctl.set_load_factor(1.02)  # a small step from the equilibrium: Newton's alone
    warm = RelaxThenNewton.on(c.scene, tol=1e-9, newton_first=10).solve(cold.state, ctl)
    assert warm.converged and warm.method == "newton" and warm.iterations <= 10
    assert np.abs(warm.state.positions() - Newton(c.scene).solve(cold.state, ctl).require().state.positions()).max() \
        <= 1e-6 * L


def circle_fit(P):
    """Centre, radius and normal of the best circle through points P (n, 3)."""
    c0 = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - c0)
    n = vt[2]
    u, v = vt[0], vt[1]
    xy = np.column_stack([(P - c0) @ u, (P - c0) @ v])
    A = np.column_stack([2 * xy, np.ones(len(xy))])
    sol, *_ = np.linalg.lstsq(A, (xy**2).sum(axis=1), rcond=None)
    centre = c0 + sol[0] * u + sol[1] * v
    R = np.sqrt(sol[2] + sol[0] ** 2 + sol[1] ** 2)
    return centre, R, n, np.abs(np.linalg.norm(P - centre, axis=1) - R).max(), np.abs((P - c0) @ n).max()


@pytest.mark.parametrize("turns", [0.25, 1.0])
def test_end_moment_bends_into_exact_circular_arc(turns):
    """Under an end moment M the discrete rod is a polygon inscribed in a circle (exactly), with
    the edge turning angle theta = M L0/EI; for M = 2 pi EI/L it closes into a full circle."""
    L, n = 1000.0, 24
    M = 2.0 * np.pi * turns * EI / L
    c = cantilever(n, length=L, tip_moment=(0.0, M, 0.0))
    m = c.model
    r = Relaxation(c.scene, tol=1e-10).solve(m.state(), m.control())
    assert r.converged
    P = r.state.positions()
    centre, R, normal, off_circle, off_plane = circle_fit(P)
    theta = M * (L / n) / EI
    assert off_circle <= 1e-8 * L and off_plane <= 1e-8 * L
    assert R == pytest.approx((L / n) / (2.0 * np.sin(theta / 2.0)), rel=1e-8)
    if turns == 1.0:
        assert np.linalg.norm(P[c.tip_nodes[0]] - P[0]) <= 1e-8 * L


def tip_error_arc(n, L=1000.0, quarter=0.5):
    M = 2.0 * np.pi * quarter * EI / L  # half circle
    c = cantilever(n, length=L, tip_moment=(0.0, M, 0.0))
    r = newton_path(c.scene, 4)
    R, Th = EI / M, L * M / EI
    exact = np.array([R * np.sin(Th), 0.0, -R * (1.0 - np.cos(Th))])
    return np.linalg.norm(r.state.positions()[c.tip_nodes[0]] - exact) / L


def tip_error_timoshenko(n, L=1000.0, d=250.0):
    sec, mat = Section.circle(d), Material(2.0, 0.2)
    P = 1e-3 * 3.0 * mat.E * sec.I2 / L**2  # deflection ~1e-3 L: nonlinear terms ~1e-6
    c = cantilever(n, length=L, tip_force=(0.0, 0.0, -P), section=sec, material=mat)
    m = c.model
    r = Newton(c.scene).solve(m.state(), m.control())
    assert r.converged
    bending, shear = P * L**3 / (3.0 * mat.E * sec.I2), P * L / (sec.k1 * mat.G * sec.A)
    assert shear > 0.02 * bending  # shear matters at this slenderness
    w = -r.state.positions()[c.tip_nodes[0]][2]
    return abs(w - (bending + shear)) / (bending + shear)


@pytest.mark.parametrize("error", [tip_error_arc, tip_error_timoshenko], ids=["arc", "timoshenko"])
def test_tip_error_falls_at_second_order(error):
    ns = [6, 12, 24, 48]
    e = np.array([error(n) for n in ns])
    rates = np.log2(e[:-1] / e[1:])
    assert e[-1] < 1e-3
    assert np.all((rates > 1.8) & (rates < 2.2)), (e, rates)


def test_follow_under_displacement_control_moves_the_clamp():
    """``follow`` with ``displacement_setter``: an unloaded cantilever whose clamp moves by u along
    a direction is translated rigidly by u (nm), with no reaction."""
    from warpgecko.protocol import displacement_setter

    c = cantilever(8)
    m = c.model
    steps = follow(Newton(c.scene), m.state(), m.control(), [10.0, 25.0], setter=displacement_setter((0, 0.6, 0.8)))
    x0 = m.host["node_X0"]
    for step, u in zip(steps, (10.0, 25.0)):
        np.testing.assert_allclose(step.state.positions() - x0, np.broadcast_to(u * np.array([0, 0.6, 0.8]), x0.shape),
                                   atol=1e-9)
        assert np.abs(step.reactions[0][0]).max() < 1e-9

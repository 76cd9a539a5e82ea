"""The implicit pseudo-time relaxation (``solvers.pseudo_time``): it lands where the explicit
relaxation lands, reports what it cannot reach, and solves every copy of a batch on its own."""
import numpy as np
import pytest

from warpgecko import Newton
from warpgecko.cantilever import cantilever
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import SpatulaParams, build_spatula
from warpgecko.solvers.convergence import Tolerances
from warpgecko.solvers.pseudo_time import PseudoTime
from warpgecko.solvers.route import route_settings, solver_route

MESH = {"n_pad": 100, "n_shaft": 10}


@pytest.fixture(scope="module")
def spatula():
    return build_spatula(SpatulaParams(**MESH), device="cpu")


def route(scene, steps):
    return solver_route(scene, **route_settings(spatula_settings("fast", **MESH, implicit_steps=steps)))


def at(scene, z):
    ctl = scene.control()
    ctl.set_displacement((0.0, 0.0, z))
    return ctl


def test_the_first_touch_lands_where_the_relaxation_lands(spatula):
    # the straight spatula lowered 5 nm onto the substrate: Newton alone cannot take the step
    sc = spatula.scene
    ctl = at(sc, -5.0)
    implicit = route(sc, 400).solve(sc.state(), ctl)
    explicit = route(sc, 0).solve(sc.state(), ctl)
    assert implicit.converged and explicit.converged, (implicit.message, explicit.message)
    assert implicit.copy_method == ["implicit+newton"]
    assert explicit.copy_method == ["relax-viscous+newton"]
    dx = np.abs(implicit.state.positions() - explicit.state.positions()).max()
    assert dx < 1e-9  # nm: the same equilibrium, both finished by Newton to its tolerances
    assert implicit.copy_iterations[0] < 400


def test_a_flow_it_cannot_settle_in_its_budget_is_relaxed_instead(spatula):
    # a 150 nm jump-to-contact in one step: the pad zips down the whole adhesion zone
    sc = spatula.scene
    ctl = at(sc, -150.0)
    tight = route(sc, 20)
    flow = tight.implicit.solve(sc.state(), ctl)
    assert not flow.converged and "no equilibrium within 20 pseudo-time steps" in flow.message
    res = tight.solve(sc.state(), ctl)
    assert res.converged and res.copy_method == ["relax-viscous+newton"]


def test_it_converges_to_newtons_equilibrium_and_to_its_tolerances():
    c = cantilever(40, tip_force=(0.0, 0.0, -40.0))  # a large deflection
    newton = Newton(c.scene, tangent="exact")
    tol = Tolerances(1e-9, 1e-11)
    res = PseudoTime(newton, tol).solve(c.scene.state(), c.scene.control())
    assert res.converged, res.message
    assert res.residual[0] <= tol.force and res.displacement_residual[0] <= tol.displacement
    ref = newton.solve(c.scene.state(), c.scene.control())
    assert ref.converged
    deflection = np.abs(ref.state.positions()[-1, 2])
    assert deflection > 0.2 * 1000.0  # nonlinear: a fifth of the length or more
    assert np.abs(res.state.positions() - ref.state.positions()).max() < 1e-6 * deflection


def test_each_copy_of_a_batch_is_solved_on_its_own():
    # two copies under different load factors give, each, what the copy alone gives, to the bit
    tol = Tolerances(1e-9, 1e-11)

    def flow(copies, factors):
        c = cantilever(20, tip_force=(0.0, 0.0, -40.0), copies=copies)
        ctl = c.scene.control()
        ctl.set_load_factor(factors)
        return c.scene.model.n_nodes // copies, PseudoTime(Newton(c.scene, tangent="exact"), tol).solve(
            c.scene.state(), ctl), c.scene.state().positions()

    n, both, x0 = flow(2, [1.0, 0.3])
    assert both.converged, both.message
    x = both.state.positions()
    u = x - x0
    assert np.abs(u[:n] - u[n:]).max() > 100.0  # nm: different deflections
    for c, factor in enumerate((1.0, 0.3)):
        _, alone, _ = flow(1, [factor])
        assert np.array_equal(x[c * n:(c + 1) * n], alone.state.positions())
        assert both.copy_iterations[c] == alone.copy_iterations[0]


@pytest.mark.parametrize("kw, match", [({"max_steps": 0}, "max_steps"), ({"theta_max": 1.0}, "theta_max"),
                                       ({"theta_max": 0.0}, "theta_max")])
def test_bad_settings_are_named(kw, match):
    c = cantilever(4, tip_force=(0.0, 0.0, -1.0))
    with pytest.raises(ValueError, match=match):
        PseudoTime(Newton(c.scene), Tolerances(1e-6, 1e-6), **kw)

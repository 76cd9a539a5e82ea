"""Newton's pre-smoothing of its start (``solvers.newton``, ``presmooth``): it lands where the
route lands, ends exactly as plain Newton where its smoothed start fails, and refuses bad input."""
import numpy as np
import pytest

from warpgecko import Newton
from warpgecko.cantilever import cantilever
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import SpatulaParams, build_spatula
from warpgecko.solvers.route import route_settings, solver_route

MESH = {"n_pad": 100, "n_shaft": 10}


@pytest.fixture(scope="module")
def pressed():
    """The coarse spatula pressed onto the substrate in 4 nm steps by the plain route, to z = -27 nm."""
    sp = build_spatula(SpatulaParams(**MESH), device="cpu")
    sc = sp.scene
    route = solver_route(sc, **route_settings(spatula_settings("fast", **MESH, presmooth=0)))
    st = sc.state()
    for z in (-5.0, *np.arange(-7.0, -28.0, -4.0)):
        res = route.solve(st, at(sc, z))
        assert res.converged, res.message
        st = res.state
    return sc, route, st


def at(scene, z):
    ctl = scene.control()
    ctl.set_displacement((0.0, 0.0, z))
    return ctl


def test_a_step_plain_newton_cannot_take_is_taken_onto_the_routes_equilibrium(pressed):
    # the next 4 nm press: plain Newton fails (the route relaxes it); from the smoothed start
    # Newton converges, onto the same equilibrium
    sc, route, st = pressed
    ctl = at(sc, -31.0)
    plain = Newton(sc, tangent="exact", max_iter=25).solve(st, ctl)
    smoothed = Newton(sc, tangent="exact", max_iter=25, presmooth=3).solve(st, ctl)
    ref = route.solve(st, ctl)
    assert not plain.converged and ref.converged and ref.copy_method != ["newton"]
    assert smoothed.converged, smoothed.message
    assert np.abs(smoothed.state.positions() - ref.state.positions()).max() < 1e-9  # nm


def test_where_the_smoothed_start_fails_newton_ends_as_without_it(pressed):
    # a 40 nm press in one step: neither start converges; the smoothed copy starts again from the
    # plain start with the whole budget and ends in plain Newton's state, to the bit
    sc, _, st = pressed
    ctl = at(sc, -67.0)
    plain = Newton(sc, tangent="exact", max_iter=8).solve(st, ctl)
    smoothed = Newton(sc, tangent="exact", max_iter=8, presmooth=3).solve(st, ctl)
    assert not plain.converged and not smoothed.converged
    assert np.array_equal(smoothed.state.positions(), plain.state.positions())
    assert smoothed.copy_iterations[0] > plain.copy_iterations[0]  # both attempts are counted


def test_bad_presmooth_is_named():
    c = cantilever(4, tip_force=(0.0, 0.0, -1.0))
    with pytest.raises(ValueError, match="presmooth"):
        Newton(c.scene, presmooth=-1)
    with pytest.raises(ValueError, match="presmooth"):
        spatula_settings("fast", presmooth=-2)

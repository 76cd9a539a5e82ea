"""Arc-length continuation (``solvers.continuation``) on a cantilever: the path of a dead tip force
and of a tip moment (constant along the rod, so a follower moment too; pure bending) has no fold,
and the continuation's equilibria are those ``protocol.follow`` reaches at the same load factors;
a shallow arch snaps through a limit point, located where Newton in the load factor stops
converging. The folds of the spatula's path: tests/test_spatula.py."""
import numpy as np
import pytest

from warpgecko import Clamp, Elasticity, Material, Model, Newton, PointLoad, PointMoment, RodNetwork, Scene, Section
from warpgecko.protocol import follow, set_load_factor
from warpgecko.solvers.continuation import Continuation

L, N = 1000.0, 20


def cantilever(load: str):
    net = RodNetwork()
    edges = net.add_polyline(np.linspace([0, 0, 0], [L, 0, 0], N + 1), Section.circle(100.0), Material(2.0, 0.2),
                             d1=(0, 0, 1))
    root = net.add_boundary_frame(edges[0])
    m = Model(net, device="cpu")
    EI = 2.0 * np.pi * 100.0**4 / 64.0
    if load == "force":  # P L^2 / EI = 5
        effect, scale = PointLoad(m, [N], (0.0, 0.0, -5.0 * EI / L**2)), 5.0 * EI / L**2
    else:  # M L / EI = pi: the tip turns by 180 degrees, the rod a half circle
        tip_frame = int(net.arrays()["edge_frame"][edges[-1]])
        effect, scale = PointMoment(m, [tip_frame], (0.0, -np.pi * EI / L, 0.0)), np.pi * EI / L**2
    scene = Scene(m, [Elasticity(m), effect], [Clamp(m, nodes=[0], frames=[root])], force_scale=scale,
                  length_scale=L)
    return m, scene


@pytest.mark.parametrize("load", ["force", "moment"])
def test_continuation_without_fold_matches_follow(load):
    m, scene = cantilever(load)
    cont = Continuation(scene, set_load_factor, ds=40.0, ds_max=80.0, u_scale=L)
    res = cont.trace(scene.state(), scene.control(), 0.0, stop=lambda p, r: p.u >= 1.0)
    lam = res.u
    assert not res.folds and not res.bifurcations
    assert np.all(np.diff(lam) > 0) and len(lam) >= 5
    assert all(v == 0 for v in res.segment_index.values())  # one stable segment
    steps = follow(Newton(scene), m.state(), scene.control(), lam[1:])
    for p, step in zip(res.points[1:], steps):
        assert np.abs(p.state.positions() - step.state.positions()).max() < 1e-8 * L
    if load == "moment":  # pure bending: the nodes on one circle touching the axis at the clamp, of
        x = res.points[-1].state.positions()[1:]  # radius EI/M up to the discretisation's O(h^2)
        R_nodes = (x[:, 0] ** 2 + x[:, 2] ** 2) / (2.0 * x[:, 2])
        assert np.ptp(R_nodes) < 1e-6 * L
        assert R_nodes.mean() == pytest.approx(L / (np.pi * res.points[-1].u), rel=(1.0 / N) ** 2)


def test_setter_must_be_affine_and_steps_positive():
    m, scene = cantilever("force")
    with pytest.raises(ValueError, match="ds"):
        Continuation(scene, set_load_factor, ds=0.0)
    cont = Continuation(scene, lambda ctl, u: ctl.set_load_factor(u * u), ds=10.0)
    with pytest.raises(ValueError, match="setter must"):
        cont.trace(scene.state(), scene.control(), 0.5, stop=lambda p, r: True)


def shallow_arch():
    """A clamped shallow circular arch (span 1000 nm, rise 60 nm, 32 elements, in-plane thickness
    20 nm, 200 nm deep so that it cannot buckle out of its plane) under a dead load at a quarter of
    its span: its path in the load factor snaps through a limit point."""
    span, rise, N = 1000.0, 60.0, 32
    R = (span**2 / 4 + rise**2) / (2 * rise)
    th = np.linspace(-np.arcsin(span / 2 / R), np.arcsin(span / 2 / R), N + 1)
    net = RodNetwork()
    edges = net.add_polyline(np.column_stack([R * np.sin(th), np.zeros(N + 1), R * np.cos(th) - (R - rise)]),
                             Section.rectangle(200.0, 20.0, 0.2), Material(2.0, 0.2), d1=(0, 1, 0))
    ends = [net.add_boundary_frame(edges[0]), net.add_boundary_frame(edges[-1])]
    m = Model(net, device="cpu")
    F = 200.0 * (2.0 * 200.0 * 20.0**3 / 12.0) / span**2  # nN
    scene = Scene(m, [Elasticity(m), PointLoad(m, [N // 4], (0.0, 0.0, -F))], [Clamp(m, nodes=[0, N], frames=ends)],
                  force_scale=F, length_scale=span)
    return scene, span


def test_limit_point_of_a_shallow_arch_is_where_newton_stops():
    scene, span = shallow_arch()
    cont = Continuation(scene, set_load_factor, ds=5.0, ds_max=20.0, u_scale=span, fold_tol=1e-8)
    res = cont.trace(scene.state(), scene.control(), 0.0, stop=lambda p, r: len(r.folds) >= 2 and p.u > r.folds[0].u)
    assert [f.kind for f in res.folds] == ["max", "min"] and not res.bifurcations
    assert res.segment_index == {0: 0, 1: 1, 2: 0}  # stable, one unstable mode, stable again
    fold = res.folds[0]
    assert abs(fold.eigenvalue) < 1e-6 * cont.eigenvalue_near_zero(res.points[0].state, scene.control())
    # Newton in the load factor alone, from the stable branch: it converges up to the fold and not past it,
    # and next to the fold the equilibrium moves as sqrt(lambda_C - lambda)
    start = [p for p in res.points if p.segment == 0][-3].state
    nt, ctl, moved = Newton(scene, tangent="exact"), scene.control(), []
    x_fold = res.points[fold.point].state.positions()
    for d in (1e-6, 1e-7):
        ctl.set_load_factor(fold.u - d)
        below = nt.solve(start, ctl)
        assert below.converged
        moved.append(np.abs(below.state.positions() - x_fold).max())
        ctl.set_load_factor(fold.u + d)
        assert not nt.solve(start, ctl).converged
    assert moved[0] / moved[1] == pytest.approx(np.sqrt(10.0), rel=0.1)

"""Arc-length continuation (``solvers.continuation``) on a cantilever: the path of a dead tip force
and of a tip moment (constant along the rod, so a follower moment too; pure bending) has no fold,
and the continuation's equilibria are those ``protocol.follow`` reaches at the same load factors.
The folds of the spatula's path: tests/test_spatula.py."""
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

"""Batching, bad input, failure reporting, and effects that a scene does not list."""
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from warpgecko import (Clamp, Elasticity, Material, Model, Newton, PointLoad, Relaxation, RodNetwork, Scene,
                       Section)
from warpgecko.cantilever import cantilever, cantilever_network
from warpgecko.protocol import follow

EI = 2.0 * np.pi * 100.0**4 / 64.0


def test_batched_copies_with_own_parameters_match_single_solves():
    """B copies of one topology, each with its own modulus and load, solved in one launch, equal
    the copies solved one by one."""
    Es, loads = [1.0, 2.0, 4.0], [2.0, 5.0, 9.0]
    L, n = 1000.0, 16
    nets = [cantilever_network(n, L, material=Material(E, 0.2)) for E in Es]
    model = Model(nets)
    per_n, per_f = nets[0].n_nodes, nets[0].n_frames
    tips = model.each_copy("node", [per_n - 1]).ravel()
    assert tips.tolist() == [per_n - 1, 2 * per_n - 1, 3 * per_n - 1]
    clamp = Clamp(model, nodes=[0], frames=[per_f - 1])  # copy-local: the same in every copy
    loads_per_copy = [[(0, 0, -p)] for p in loads]  # (n_copies, 1 node, 3)
    scene = Scene(model, [Elasticity(model), PointLoad(model, [per_n - 1], loads_per_copy)], [clamp],
                  force_scale=5.0, length_scale=L)
    batch = Relaxation(scene, tol=1e-10).solve(model.state(), model.control())
    assert batch.converged and batch.residual.shape == (3,)
    xb = batch.state.positions()
    for k, (E, p) in enumerate(zip(Es, loads)):
        c = cantilever(n, L, tip_force=(0, 0, -p), material=Material(E, 0.2), force_scale=5.0)
        one = Relaxation(c.scene, tol=1e-10).solve(c.model.state(), c.model.control())
        assert np.abs(xb[k * per_n:(k + 1) * per_n] - one.state.positions()).max() <= 1e-6 * L
    deflections = -xb[tips, 2]
    assert np.all(deflections > 0)
    assert list(np.argsort(deflections)) == list(np.argsort(np.array(loads) / np.array(Es)))  # each copy its own


@pytest.mark.parametrize("call, match", [
    (lambda: Material(-1.0), "E"),
    (lambda: Material(2.0, 0.5), "nu"),
    (lambda: Material(2.0, -1.0), "nu"),
    (lambda: Section.circle(0.0), "diameter"),
    (lambda: Section.rectangle(10.0, -5.0), "width"),
    (lambda: Section(1.0, 1.0, np.nan, 1.0, 0.8, 0.8), "I2"),
    (lambda: cantilever(10, length=-5.0), "length"),
    (lambda: cantilever(0), "n_elements"),
    (lambda: cantilever(4, tip_force=(0, 0, np.inf)), "tip_force"),
    (lambda: cantilever(4, device="tpu"), "device"),
    (lambda: cantilever(4, dtype="float16"), "dtype"),
])
def test_bad_input_names_the_parameter(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_bad_topology_and_unconstrained_motion():
    net = RodNetwork()
    net.add_node((0, 0, 0))
    with pytest.raises(ValueError, match="missing node"):
        net.add_edge(0, 3, Section.circle(10.0), Material(2.0))
    with pytest.raises(ValueError, match="finite"):
        net.add_node((0, np.nan, 0))
    model = Model(cantilever_network(4), device="cpu")
    with pytest.raises(ValueError, match="rigid-body"):
        Scene(model, [Elasticity(model)], [Clamp(model, nodes=[0])], force_scale=1.0, length_scale=1.0)
    with pytest.raises(ValueError, match="rigid-body"):
        Scene(model, [Elasticity(model)], [], force_scale=1.0, length_scale=1.0)
    with pytest.raises(ValueError, match="method"):
        Relaxation(cantilever(4, tip_force=(0, 0, -1)).scene, method="verlet")


def test_unconverged_solves_say_so_and_are_not_recorded():
    c = cantilever(20, tip_force=(0.0, 0.0, -5.0 * EI / 1000.0**2))
    m = c.model
    r = Relaxation(c.scene, tol=1e-10, max_iter=8, chunk=4).solve(m.state(), m.control())
    assert not r.converged and "limit" in r.message and r.iterations >= 8
    with pytest.raises(Exception, match="did not converge"):
        r.require()
    n = Newton(c.scene, max_iter=1).solve(m.state(), m.control())
    assert not n.converged
    from warpgecko.solvers.result import NotConverged
    with pytest.raises(NotConverged):
        follow(Relaxation(c.scene, tol=1e-10, max_iter=8, chunk=4), m.state(), m.control(), [1.0], max_cuts=1)


def test_nan_state_is_reported_not_returned():
    c = cantilever(10, tip_force=(0.0, 0.0, -1.0))
    st = c.model.state()
    x = st.positions()
    x[5] = np.nan
    st.x.assign(x)
    r = Relaxation(c.scene, tol=1e-8, max_recoveries=1).solve(st, c.model.control())
    assert not r.converged and "non-finite" in r.message


def test_unlisted_effects_are_neither_compiled_nor_launched():
    """A cantilever scene without loads or drag launches only elasticity, clamp and solver kernels,
    and the Warp modules of the unlisted effects are never built."""
    code = textwrap.dedent("""
        import warp as wp
        wp.config.quiet = True
        launched = []
        real = wp.launch
        def spy(kernel, *a, **k):
            launched.append(kernel.module.name)
            return real(kernel, *a, **k)
        wp.launch = spy
        from warpgecko import Relaxation, Newton
        from warpgecko.cantilever import cantilever
        from warpgecko.kernels.loads import drag, scaled_load
        c = cantilever(6, tip_moment=(0.0, 1e4, 0.0))   # a moment load: the scaled-load kernel is used
        m = c.model
        Relaxation(c.scene, tol=1e-9).solve(m.state(), m.control()).require()
        Newton(c.scene).solve(m.state(), m.control()).require()
        used = set(launched)
        assert any("loads.scaled" in n for n in used), used
        assert not any("drag" in n or "adhesion" in n or "tip_law" in n for n in used), used
        mods = {k.module.name: k.module for k in (drag(wp.float64), scaled_load(wp.float64))}
        assert all(not mod.execs for name, mod in mods.items() if "drag" in name), "drag module was built"
        assert any(mod.execs for name, mod in mods.items() if "scaled" in name)
        print("OK", sorted(used))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "OK" in out.stdout


def test_each_copy_maps_copy_local_indices_and_rejects_bad_ones():
    """User code names copy-local indices; the Model maps them (also for copies of different sizes)."""
    m = Model([cantilever_network(4), cantilever_network(6)])
    assert m.each_copy("node", [0, 4]).tolist() == [[0, 4], [5, 9]]
    assert m.each_copy("node", [[4], [6]]).tolist() == [[4], [11]]  # each copy its own tip
    with pytest.raises(ValueError, match=r"copy-local node indices must lie in 0\.\.4"):
        m.each_copy("node", [5])  # beyond the smaller copy
    with pytest.raises(ValueError, match="item must be"):
        m.each_copy("vertex", [0])
    with pytest.raises(ValueError, match="PointLoad value must"):
        PointLoad(m, [4], [(0, 0, 1), (0, 0, 2), (0, 0, 3)])
    clamp = Clamp(m, nodes=[0], frames=[[4], [6]])
    assert clamp.nodes.tolist() == [0, 5] and clamp.frames.tolist() == [4, 11]

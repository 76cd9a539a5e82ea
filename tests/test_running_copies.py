"""A solver that runs some copies of a batch only (``Control.run_only``): the forces launches run
those copies' terms and no other (``Stencil.terms``, the elasticity's fused launch), and give them
the forces of a launch over every term, bit for bit; a relaxation of some copies leaves the held
copies' positions and rotations exactly where they were."""
import numpy as np
import pytest

from warpgecko.gecko.spatula import SpatulaParams, build_spatula
from warpgecko.solvers.relaxation import Relaxation

COARSE = SpatulaParams(n_pad=20, n_shaft=4)
VARIANTS = [COARSE, COARSE.with_(A_H=0.14), COARSE.with_(E=4.0), COARSE.with_(alpha_sp_deg=45.0)]


@pytest.fixture(scope="module")
def batch():
    sp = build_spatula(VARIANTS, device="cpu")
    st = sp.scene.state()
    x = st.x.numpy()
    x += 0.01 * np.random.default_rng(3).standard_normal(x.shape)  # every term exerts a force
    x[:, 2] -= 9.0  # the pads near the substrate: the adhesion's terms are not negligible
    st.x.assign(x)
    return sp, st


def _forces(sp, st, running):
    ctl = sp.scene.control()
    ctl.run_only(running)
    f, tau = sp.scene.evaluate_forces(st, ctl)
    return f.numpy().copy(), tau.numpy().copy(), ctl


def test_the_forces_of_running_copies_are_those_of_all_terms_and_held_copies_get_none(batch):
    sp, st = batch
    m = sp.model
    f_all, tau_all, _ = _forces(sp, st, None)
    running = np.array([False, True, False, True])
    f, tau, ctl = _forces(sp, st, running)
    on_n, on_f = running[m.host["node_copy"]], running[m.host["frame_copy"]]
    assert np.abs(f_all[~on_n]).max() > 0 and np.abs(tau_all[~on_f]).max() > 0
    np.testing.assert_array_equal(f[on_n], f_all[on_n])
    np.testing.assert_array_equal(tau[on_f], tau_all[on_f])
    assert not f[~on_n].any() and not tau[~on_f].any()
    adhesion = sp.adhesion.stencils()[0]
    terms = adhesion.terms(ctl).numpy()
    assert len(terms) and np.all(running[adhesion._terms.copy[terms]])
    assert np.array_equal(terms, np.flatnonzero(running[adhesion._terms.copy]))


def test_run_only_none_runs_every_term_again(batch):
    sp, st = batch
    f_all, tau_all, _ = _forces(sp, st, None)
    ctl = sp.scene.control()
    ctl.run_only([True, False, False, False])
    ctl.run_only(None)
    f, tau = sp.scene.evaluate_forces(st, ctl)
    np.testing.assert_array_equal(f.numpy(), f_all)
    np.testing.assert_array_equal(tau.numpy(), tau_all)


def test_a_relaxation_of_some_copies_leaves_the_held_copies_exactly_in_place(batch):
    sp, st = batch
    m = sp.model
    ctl = sp.scene.control()
    running = np.array([True, False, True, False])
    r = Relaxation(sp.scene, tol=1e-6).solve(st, ctl, copies=running, max_iter=4000)
    start = st.copy()
    sp.scene.apply_constraints(start, ctl)  # the clamps hold every copy's shaft end
    held_n, held_f = ~running[m.host["node_copy"]], ~running[m.host["frame_copy"]]
    np.testing.assert_array_equal(r.state.x.numpy()[held_n], start.x.numpy()[held_n])
    np.testing.assert_array_equal(r.state.q.numpy()[held_f], start.q.numpy()[held_f])
    assert np.abs(r.state.x.numpy()[~held_n] - start.x.numpy()[~held_n]).max() > 1e-3  # the others moved
    assert r.copy_iterations[running].min() > 0 and not r.copy_iterations[~running].any()


def test_the_tangent_of_some_copies_is_theirs_and_their_solve_needs_no_fallback(batch):
    from warpgecko.solvers.newton import Newton
    from warpgecko.solvers.tangent import stiffness

    sp, st = batch
    nw = Newton(sp.scene)
    ctl = sp.scene.control()
    running = np.array([True, False, False, True])
    full = stiffness(sp.scene, st, True, ctl)
    part = stiffness(sp.scene, st, True, nw.tangent_control(ctl, running))
    assert nw.tangent_control(ctl, np.ones(4, dtype=bool)) is ctl  # every copy: the control itself
    on = running[nw.dof_copies]
    F, P = full.tocsr(), part.tocsr()
    assert (F[on][:, on] != P[on][:, on]).nnz == 0  # the running copies' blocks, bit for bit
    assert P[~on].nnz == 0 or not P[~on].toarray().any()  # the others' blocks left out (zero)
    g, _ = nw.forces(st, ctl)
    dq_all, ok_all = nw.factor(full)(g[nw.free])
    before = nw.linear.fallbacks
    dq, ok = nw.factor(part, running)(g[nw.free])
    assert nw.linear.fallbacks == before  # the held copies' zero blocks are not handed to SuperLU
    mine = running[nw.free_copies]
    assert ok_all.all() and np.array_equal(ok, running)
    np.testing.assert_array_equal(dq[mine], dq_all[mine])
    assert not dq[~mine].any()


def test_the_stopping_rule_of_some_copies_is_theirs(batch):
    from warpgecko.solvers.newton import Newton

    sp, st = batch
    nw = Newton(sp.scene)
    ctl = sp.scene.control()
    met_all, g_all, res_all, disp_all = nw.check(st, ctl)
    mine = np.array([False, True, True, False])
    met, g, res, disp = nw.check(st, ctl, copies=mine)
    np.testing.assert_array_equal(g, g_all)  # the forces and their measure: every copy's
    np.testing.assert_array_equal(res, res_all)
    np.testing.assert_array_equal(disp[mine], disp_all[mine])  # the displacement measure: theirs
    assert np.array_equal(met[mine], met_all[mine])
    assert np.all(disp[~mine] > disp_all[~mine])  # the others' stiffness was not taken


def test_loads_and_drag_act_on_the_running_copies_only():
    """The point loads and the viscous drag, which are not stencils, honour the running set too: a
    running copy gets what a launch over every copy gives it, a held copy nothing."""
    from warpgecko.cantilever import cantilever
    from warpgecko.effects.loads import ViscousDrag

    c = cantilever(6, tip_force=(0.0, 0.0, 1.0), tip_moment=(0.0, 2.0, 0.0), copies=3, device="cpu")
    m = c.model
    drag = ViscousDrag(m, 0.5)
    st = m.state()
    st.v.assign(np.random.default_rng(5).standard_normal((m.n_nodes, 3)))
    running = np.array([True, False, True])
    on_n, on_f = running[m.host["node_copy"]], running[m.host["frame_copy"]]
    for effect in [e for e in c.scene.effects if type(e).__name__ in ("PointLoad", "PointMoment")] + [drag]:
        every, some = [], []
        for ctl, out in ((c.scene.control(), every), (c.scene.control().for_copies(running), some)):
            f, tau = m.state().v, m.state().w  # zero vec3 arrays of the nodes' and the frames' sizes
            effect.apply(st, ctl, f, tau)
            out += [f.numpy(), tau.numpy()]
        assert np.abs(every[0][~on_n]).max() + np.abs(every[1][~on_f]).max() > 0, type(effect).__name__
        np.testing.assert_array_equal(some[0][on_n], every[0][on_n])
        np.testing.assert_array_equal(some[1][on_f], every[1][on_f])
        assert not some[0][~on_n].any() and not some[1][~on_f].any(), type(effect).__name__


def test_the_kinetic_energy_counts_the_copies_that_moved(batch):
    """A copy stopped by its iteration limit keeps the velocity it stopped with; the relaxation's
    kinetic-energy history counts it only while it moves: after its last chunk the history is that
    of a solve that never ran it."""
    sp, st = batch
    relax = Relaxation(sp.scene, chunk=400)
    limited = relax.solve(st, sp.scene.control(), max_iter=np.array([400, 0, 0, 0]))
    without = relax.solve(st, sp.scene.control(), copies=np.array([False, True, True, True]))
    assert limited.copy_reason[0].startswith("iteration limit")
    assert np.abs(limited.state.v.numpy()[sp.model.host["node_copy"] == 0]).max() > 0  # it keeps the velocity it stopped with
    n = min(len(limited.kinetic_energy), len(without.kinetic_energy))
    assert n > 3
    assert limited.kinetic_energy[1] > without.kinetic_energy[1]  # its first chunk: it moved
    np.testing.assert_array_equal(limited.kinetic_energy[2:n], without.kinetic_energy[2:n])

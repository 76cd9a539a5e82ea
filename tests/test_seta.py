"""Seta pull-off with the tip law (paper section 6): relaxation against Newton before the first
release, and a soft seta pulled through many releases."""
import numpy as np
import pytest

from warpgecko import Newton, Relaxation
from warpgecko.gecko.presets import seta_preset
from warpgecko.gecko.seta import SetaParams
from warpgecko.gecko.seta_pulloff import SetaConfig, SetaPulloff, build_seta_scene
from warpgecko.gecko.tip_law import TipLaw
from warpgecko.solvers.route import route_settings, solver_route
from test_tip_law import DATA


@pytest.fixture(scope="module")
def law():
    return TipLaw.load(DATA)


def test_relaxation_and_newton_agree_before_the_first_release(law):
    ss = build_seta_scene(SetaParams(n_per_branch=2), law, device="cpu")
    relax, newton = Relaxation(ss.scene, method="viscous", tol=1e-8), Newton(ss.scene)
    ctl, st = ss.model.control(), ss.scene.state()
    for u in (300.0, 900.0):
        ctl.set_displacement((0.0, 0.0, u))
        r = relax.solve(st, ctl).require()
        n = newton.solve(r.state, ctl).require()
        P_r = ss.scene.reactions(r.state, ctl)[0][0][0, 2]
        P_n = ss.scene.reactions(n.state, ctl)[0][0][0, 2]
        assert ss.tips.attached(r.state).all() and P_r > 0
        assert abs(P_r - P_n) <= 1e-4 * abs(P_n)
        st = r.state
    # Newton straight from the reference state reaches the same equilibrium
    cold = newton.solve(ss.scene.state(), ctl).require()
    assert np.abs(cold.state.positions() - st.positions()).max() < 1e-3


def test_soft_seta_pull_through_many_releases_stays_finite(law):
    """With the scenarios' route (the implicit flow through the jump-offs, then Newton)."""
    ss = build_seta_scene(SetaParams(H_sp=law_H(), n_per_branch=2).soft(), law, device="cpu")
    solver = solver_route(ss.scene, **route_settings(seta_preset(soft=True)))
    res = SetaPulloff(ss, solver, SetaConfig(du=3000.0, u_max=40000.0), progress=False).run()
    pull = res.pull_rows()
    n_att = [r.n_attached for r in res.rows]
    assert all(np.isfinite(r.P) and np.isfinite(r.state.positions()).all() for r in res.rows)
    assert all(b <= a for a, b in zip(n_att, n_att[1:]))  # pulling never re-attaches a tip
    assert n_att[0] == 256 and n_att[-1] == 0
    print("tips switched per solve:", [r.switched for r in res.rows if r.switched])
    assert max(r.switched for r in res.rows) >= 10  # many tips released within one step (a hard case)
    assert sum(r.branch == "cascade" for r in res.rows) >= 3
    assert max(r.residual for r in res.rows) <= 1e-6
    assert max(r.P for r in pull) > 0
    # the tips are the only loads besides the clamp: their forces add up to the clamp's load, up to
    # the out-of-balance forces that the tolerance leaves at the free nodes (each <= 1e-6 F_s)
    bound = ss.model.n_nodes * 1e-6 * ss.scene.force_scale
    for r in pull:
        assert abs(ss.tips.tip_forces(r.state).sum() - r.P) <= bound


def law_H():
    import json
    return json.loads(DATA.read_text())["H_sp_nm"]


def test_each_step_continues_its_branch_and_cascades_flow(law):
    """``SetaConfig.newton_first_step``: the route tries Newton first at the first solve of every
    step and never in a release cascade. Where the branch the step starts on reaches the step's u,
    the step's equilibrium is on it: Newton along the step in ten sub-steps from the previous
    equilibrium (the quasi-static path, the tips' branches held) lands on it to 1e-6 nm (the flow
    alone, newton_first_step=0, does not at this mesh and step: docs/benchmarks.md). Every recorded
    equilibrium is stable (``SetaConfig.check_stability``)."""
    ss = build_seta_scene(SetaParams(H_sp=law_H(), n_per_branch=2), law, device="cpu")
    du = 100.0
    solver = solver_route(ss.scene, **route_settings(seta_preset()))
    calls = []
    solve = solver.solve

    def spy(state, control, **kw):
        calls.append(kw.get("newton_first", solver.newton_first))
        return solve(state, control, **kw)
    solver.solve = spy
    res = SetaPulloff(ss, solver, SetaConfig(du=du, u_max=6000.0, newton_first_step=25, check_stability=True),
                      progress=False).run()
    solver.solve = solve
    first = [k == 0 or r.u != res.rows[k - 1].u for k, r in enumerate(res.rows)]
    assert not all(first)  # some steps had release cascades
    assert calls == [25 if f else 0 for f in first]
    ctl, prev, on_path = ss.scene.control(), None, 0
    for r, f in zip(res.rows, first):
        if f and prev is not None:
            st = prev
            for j in range(1, 11):
                ctl.set_displacement((0.0, 0.0, r.u - du + j * du / 10))
                path = solver.newton.solve(st, ctl)
                if not path.converged:
                    break  # the branch ends at a fold inside the step: a jump
                st = path.state
            else:
                assert np.abs(st.positions() - r.state.positions()).max() < 1e-6, f"u = {r.u} nm"
                on_path += 1
        if r.branch == "pull":
            prev = r.state
    assert on_path >= 20
    assert [r.negative_eigenvalues for r in res.rows] == [0] * len(res.rows)  # every landing stable
    with pytest.raises(ValueError, match="newton_first_step"):
        SetaPulloff(ss, Relaxation(ss.scene), SetaConfig(newton_first_step=25))

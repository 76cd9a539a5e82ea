"""The spatula submodel: geometry (section 2.3, table 2), and the pull-off scenario on a coarse
mesh (paper section 5): states A-E, relaxation against Newton, outputs and the Rerun recording."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from warpgecko.gecko.spatula import SpatulaParams, build_spatula

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "spatula_pulloff.py"


def test_geometry_matches_the_paper_reading():
    p = SpatulaParams()
    assert p.width(0.0) == pytest.approx(150.0)
    assert p.width(p.r_p) == pytest.approx(p.w_p)
    assert p.width(p.L_p) == pytest.approx(p.w_s1) and p.width(p.L_sp) == pytest.approx(p.w_s2)
    assert p.pad_area_um2() == pytest.approx(0.0539, abs=5e-4)  # NOTES: 0.0539 (paper: "about 0.055")
    assert p.rigid_pulloff_uN() == pytest.approx(6.66, abs=0.05)  # 0.1236 GPa x area (paper: 6.8 uN)
    rect, circ, mid = p.section(250.0), p.section(400.0), p.section(325.0)
    assert rect.A == pytest.approx(p.h * p.width(250.0)) and circ.A == pytest.approx(np.pi / 4 * p.width(400.0) ** 2)
    assert mid.A == pytest.approx(0.5 * (rect.A + circ.A)) and mid.I2 == pytest.approx(0.5 * (rect.I2 + circ.I2))
    assert rect.I2 == pytest.approx(p.width(250.0) * p.h**3 / 12)  # bending the thin way
    sp = build_spatula(SpatulaParams(n_pad=30, n_shaft=5), device="cpu")
    x = sp.model.host["node_X0"]
    assert x[-1, 2] - x[0, 2] == pytest.approx(1000.0 * np.sin(np.pi / 3))  # straight, inclined by 60 degrees
    assert x[0, 2] - 0.5 * p.h * np.cos(np.pi / 3) == pytest.approx(p.initial_gap)  # lowest corner above z = 0


@pytest.mark.parametrize("n_rows", [2, 3])
def test_predictor_extrapolates_exactly_along_a_path_of_its_order(n_rows):
    """Positions and rotations that vary in z as polynomials of the predictor's order (secant from
    two rows, quadratic from three; rotations about one axis) are predicted exactly; a row whose
    spacing is less than half the step is dropped (the last state alone remains)."""
    from warpgecko import so3
    from warpgecko.gecko.spatula_pulloff import CopyProtocol, Row, _Batch

    sp = build_spatula(SpatulaParams(n_pad=30, n_shaft=5), device="cpu")
    x0, q0 = sp.model.state().positions(), sp.model.state().rotations()
    rng = np.random.default_rng(3)
    b, c = rng.normal(size=x0.shape), rng.normal(size=x0.shape) * (n_rows == 3)
    axis = rng.normal(size=(len(q0), 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = lambda z: 0.01 * z + 0.002 * z * z * (n_rows == 3)  # noqa: E731

    def at(z):
        st = sp.model.state()
        st.x.assign(x0 + b * z + c * z * z)
        st.q.assign(so3.quat_mul(so3.quat_from_rotvec(angle(z) * axis), q0))
        return Row(z, 0.0, "A-C", st, 0.0, 0.0, 0.0, 0, 0.0, "test")

    path = [at(z) for z in (-2.0, 0.0, 2.0)[3 - n_rows:]]
    pred, exact = sp.model.state(), at(4.0).state
    _Batch(sp.model).assemble([CopyProtocol._predict(path, 4.0)], pred)  # where a Prediction is evaluated
    assert np.abs(pred.positions() - exact.positions()).max() <= 1e-9 * np.abs(exact.positions()).max()
    dq = so3.spin_between(pred.rotations(), exact.rotations())
    assert np.abs(dq).max() <= 1e-9
    assert CopyProtocol._predict(path, 2.0 + 4.5 * (n_rows - 1)) is path[-1].state  # beyond twice the spacing


@pytest.mark.parametrize("kw, match", [
    ({"n_pad": 0}, "n_pad"), ({"alpha_sp_deg": 95.0}, "alpha_sp_deg"), ({"h": -1.0}, "h"),
    ({"L_p": 1200.0}, "L_p"), ({"adhesion": "glue"}, "adhesion"), ({"E": 0.0}, "E"),
    ({"r_p": 200.0}, "r_p"), ({"quadrature": "simpson"}, "quadrature"),
])
def test_bad_parameters_are_named(kw, match):
    with pytest.raises(ValueError, match=match):
        SpatulaParams(**kw)


@pytest.fixture(scope="module")
def coarse_run(tmp_path_factory):
    """The scenario on a coarse mesh (100 + 10 elements, 3 nm at the pad, 5 nm steps), with the
    Newton check and the continuation through the folds. Coarser pads (7.5 nm elements at 40 + 8) peel by element-sized front jumps whose
    sequence depends on round-off (the protocol records them as "front jump"; docs/model.md)."""
    out = tmp_path_factory.mktemp("spatula")
    rrd = out / "spatula.rrd"
    cmd = [sys.executable, str(SCENARIO), "--out", str(out), "--device", "cpu", "--n-pad", "100", "--n-shaft", "10",
           "--du", "5", "--solver", "relax", "--quiet", "--newton-check", "--continuation", "--record", str(rrd)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    assert res.returncode == 0, res.stderr[-3000:]
    return out, rrd, json.loads((out / "spatula_pulloff.json").read_text())


def test_pulloff_finds_states_A_to_E(coarse_run):
    out, _, s = coarse_run
    st = {k: v["u_nm"] for k, v in s["states"].items()}
    assert st["A"] == pytest.approx(-50.0) and st["B"] == pytest.approx(0.0)
    assert st["A"] < st["B"] < st["D"] < st["C"] <= st["E"]
    assert abs(s["states"]["B"]["P_nN"]) < 1e-2
    assert s["P_max_nN"] > 0 and s["states"]["C"]["P_nN"] > 0  # the pad holds until the jump-off
    assert abs(s["states"]["E"]["P_nN"]) < 0.01 * s["P_max_nN"] * 10  # released
    assert 600.0 < s["H_sp_nm"] < 750.0  # paper: 670 nm
    assert s["rigid_pulloff_uN"] * 1e3 > 100 * s["P_max_nN"]  # peeling: far below the rigid estimate


def test_the_iterations_of_all_solves_include_the_bisections_failed_ones(coarse_run):
    """``iterations_total`` counts the recorded equilibria (the CSV's rows); ``iterations_all_solves``
    every solve asked for, so also the midpoints of a jump's bisection that jumped (their
    relaxations stopped by the protocol) and are not recorded."""
    out, _, s = coarse_run
    with open(out / "spatula_pulloff.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert s["iterations_total"] == sum(int(float(r["iterations"])) for r in rows)
    assert s["iterations_all_solves"] > s["iterations_total"]


def test_relaxation_agrees_with_newton_on_the_stable_branches(coarse_run):
    _, _, s = coarse_run
    chk = s["newton_check"]
    assert chk["rows"] > 100
    # next to a fold (the located ends of the jumps) the paper's tangent converges too slowly for
    # 100 iterations, and the tangent's smallest eigenvalue is small, so the relaxation's residual
    # tolerance (1e-6 nN) allows a larger error in P there than on the rest of the branches
    assert len(chk["rows_recomputed_with_exact_tangent"]) <= 0.05 * chk["rows"]
    assert chk["max_rel_dP_off_folds"] <= 1e-4
    assert chk["max_rel_dP"] <= 1e-3
    # the paper's approximate adhesion tangent (eqs. 25-29): Newton converges, linearly, as measured
    assert chk["solves_showing_an_order"] > 50
    assert 0.5 < chk["order_of_convergence_median"] < 1.5


def test_outputs_csv_png_and_tip_law(coarse_run):
    out, _, s = coarse_run
    rows = list(csv.DictReader(open(out / "spatula_pulloff.csv")))
    assert len(rows) == s["n_rows"]
    branches = {r["branch"] for r in rows}
    assert {"B-A", "A-C", "jump-off", "C-E", "E-D", "jump-to-contact", "D-B"} <= branches
    assert sum(r["branch"] == "jump-off" for r in rows) == 1
    assert (out / "spatula_pulloff.png").stat().st_size > 20_000
    law = s["tip_law"]
    assert set(law["coef"]) == {"AB", "BC", "DE"} and law["degrees"] == {"AB": 4, "BC": 8, "DE": 8}
    assert law["u_C_nm"] == pytest.approx(s["states"]["C"]["u_nm"])
    assert not list(out.parent.glob(".*staging-*"))


def test_recording_has_the_load_step_timeline(coarse_run):
    pytest.importorskip("rerun")
    from warpgecko.io.recording import read_recording

    out, rrd, s = coarse_run
    info = read_recording(rrd)
    assert {"spatula/centreline", "curve/A-C", "curve/E-D", "curve/jump-off", "substrate"} <= set(info["entities"])
    assert info["steps_per_entity"]["spatula/centreline"] == s["n_rows"]
    assert info["timelines"] == ["load_step", "u_pm"] and info["blueprint"]["timeline"] == "u_pm"


def test_csv_and_json_define_P_max_alike(coarse_run):
    out, _, s = coarse_run
    rows = list(csv.DictReader(open(out / "spatula_pulloff.csv")))
    assert {r["kind"] for r in rows} == {"equilibrium", "jump"}
    assert all(r["kind"] == "jump" for r in rows if r["branch"] in ("jump-off", "jump-to-contact"))
    pull = [float(r["P_nN"]) for r in rows if r["branch"] == "A-C"]
    assert max(pull) == pytest.approx(s["P_max_nN"], rel=1e-12) and "'A-C'" in s["P_max_definition"]


# ---------------------------------------------------------------------- the continuation (coarse_run)
def _path(coarse_run):
    out, _, s = coarse_run
    c = json.loads((out / "spatula_continuation.json").read_text())
    rows = list(csv.DictReader(open(out / "spatula_continuation.csv")))
    cols = {k: np.array([float(r[k]) if k != "stable" else r[k] == "True" for r in rows]) for k in rows[0]}
    return s, c, cols


def test_continuation_locates_C_and_D_where_the_protocol_bisects_them(coarse_run):
    s, c, _ = _path(coarse_run)
    assert c["u_C_nm"] == pytest.approx(s["states"]["C"]["u_nm"], abs=0.05)  # the relaxation's bisection: 0.05 nm
    assert c["u_D_nm"] == pytest.approx(s["states"]["D"]["u_nm"], abs=0.05)
    assert c["fold_C"]["bracket_u_nm"] <= 1e-3 and c["fold_D"]["bracket_u_nm"] <= 1e-3
    assert c["folds"][0]["kind"] == "max" and c["folds"][-1]["kind"] == "min"


def test_newton_alone_locates_the_folds_as_the_relaxation_does(coarse_run):
    """The Newton route solves a jump's bisection midpoints by Newton alone (``locate_solver``):
    where Newton does not converge the midpoint counts as past the fold, with no relaxation. Its C
    and D lie on the stable side of the continuation's folds (located to 1e-3 nm), within the
    bisection's 0.05 nm, as the relaxation's bisection (coarse_run) finds them."""
    from warpgecko.gecko.spatula_batch import run_batch

    s, c, _ = _path(coarse_run)
    r = run_batch([SpatulaParams(n_pad=100, n_shaft=10)], accuracy="fast", n_pad=100, n_shaft=10, du=5.0,
                  progress=False)[0]
    assert r["status"] == "ok", r["reason"]
    tol = 0.05 + c["fold_C"]["bracket_u_nm"]
    assert c["u_C_nm"] - tol <= r["u_jump_off_nm"] <= c["u_C_nm"] + 1e-3
    assert c["u_D_nm"] - 1e-3 <= r["u_jump_to_contact_nm"] <= c["u_D_nm"] + tol
    assert r["P_max_nN"] == pytest.approx(s["P_max_nN"], rel=1e-4)  # the pull branch, to the relaxation's tolerance


def test_unstable_branch_is_continuous_and_joins_both_folds(coarse_run, tmp_path):
    out, _, s = coarse_run
    _, c, cols = _path(coarse_run)
    seg, last = cols["segment"], cols["segment"].max()
    assert cols["u_nm"][0] == pytest.approx(s["states"]["C"]["u_nm"], abs=1e-9)  # starts at the protocol's C
    assert cols["stable"][seg == 0].all() and cols["stable"][seg == last].all()
    # between the folds C and D: unstable pieces (one negative eigenvalue), at most short stable ones
    # (the pad's front jumps of one element next to C); the long piece ending at D is unstable
    inner = (seg > 0) & (seg < last)
    assert (~cols["stable"][inner]).sum() > 0.5 * inner.sum() and not cols["stable"][seg == last - 1].any()
    assert cols["u_nm"][seg == last - 1].min() == pytest.approx(c["u_D_nm"], abs=1e-3)
    # no step of the path comes near the jump it replaces (P_C down to the released branch)
    rel = seg == last
    order = np.argsort(cols["u_nm"][rel])
    P_rel_C = np.interp(c["u_C_nm"], cols["u_nm"][rel][order], cols["P_nN"][rel][order])
    assert np.abs(np.diff(cols["P_nN"])).max() < 0.1 * (c["P_C_nN"] - P_rel_C)
    # past D the path runs on the protocol's push-back branch E-D
    rows = list(csv.DictReader(open(out / "spatula_pulloff.csv")))
    push = np.array([(float(r["u_nm"]), float(r["P_nN"])) for r in rows if r["branch"] == "E-D"])
    ur, Pr = cols["u_nm"][rel][order], cols["P_nN"][rel][order]
    inside = (push[:, 0] > ur[0]) & (push[:, 0] < ur[-1])
    assert inside.sum() >= 10
    assert np.abs(np.interp(push[inside, 0], ur, Pr) - push[inside, 1]).max() < 1e-3 * s["P_max_nN"]
    assert (out / "spatula_continuation.png").stat().st_size > 20_000


def test_hysteresis_is_the_clamp_work_over_the_protocols_cycle(coarse_run):
    _, c, cols = _path(coarse_run)
    # the continuation's loop (its released branch and folds) against the trapezoid on the protocol's
    # recorded pull and push-back rows between its D and C (5 nm steps, jumps bisected to 0.05 nm)
    assert c["hysteresis_aJ"] > 0
    assert c["hysteresis_aJ"] == pytest.approx(c["protocol_cycle_work_aJ"], rel=2e-3)
    assert c["max_jump_off_barrier_aJ"] > 0 and c["max_jump_to_contact_barrier_aJ"] > 0


# ---------------------------------------------------------------------- a release by a small movement
def _small_spatula():
    return build_spatula(SpatulaParams(n_pad=30, n_shaft=5), device="cpu")


def _drive_pull(fold_z: float, adhered_past: float, moved_past: float, cfg=None, solver: str = "test",
                requests: list | None = None, sp=None):
    """``CopyProtocol.advance`` on the pull branch (with ``_releases``) against a scripted answer
    per requested z, no solver: the spatula (``sp``, default ``_small_spatula()``) shifts by 0.1 nm
    per nm of clamp travel and, past ``fold_z``, also by ``moved_past`` nm (less than the jump
    detector's limit, 10 |du| + 2 nm) while its adhered length falls from 18 to ``adhered_past`` nm.
    ``cfg``: the protocol's settings (default 5 nm steps); ``solver``: the answers' solver name;
    ``requests``: a list that receives every request."""
    from warpgecko.gecko.spatula_pulloff import CopyProtocol, PulloffConfig, Row

    sp = sp or _small_spatula()
    x0 = sp.model.state().positions()
    cfg = cfg or PulloffConfig(du=5.0)
    proto = CopyProtocol(cfg, sp.params, sp.clamp_height0)

    def answer(z: float) -> Row:
        st = sp.model.state()
        past = z > fold_z
        st.x.assign(x0 + 0.1 * z + (moved_past if past else 0.0))
        return Row(z, 1.0 if past else 6.5, "A-C", st, adhered_past if past else 18.0, 0.0, 0.2, 1, 0.0, solver)

    gen = proto.advance([answer(0.0)], 30.0, cfg.du, "A-C", "jump-off", "C-E", on_jump=lambda: None,
                        is_jump=proto._releases)
    req = next(gen)
    while True:
        try:
            if requests is not None:
                requests.append(req)
            row = answer(req.z)
            row.branch = req.branch
            req = gen.send(row)
        except StopIteration as done:
            return done.value


def test_a_pull_step_that_peels_the_pad_is_the_jump_off_however_little_it_moved():
    """Docs/model.md, protocol (2026-12-17): a stiff spatula (E = 2.31 GPa, 100 + 10 elements,
    5 nm steps) peeled from 18 to 3 nm adhered in one step moving no node farther than 49.96 nm,
    below the detector's 52 nm, so its pull went on under the full law to the end-on hold. A step
    that loses adhered length and passes the jump-off test (at most half of it left) is a jump;
    a smaller loss that moves little is the front peeling on, and no jump."""
    rows, c = _drive_pull(fold_z=12.3, adhered_past=3.0, moved_past=20.0)
    assert c is not None and rows[c + 1].branch == "jump-off"
    assert rows[c].z == pytest.approx(12.3, abs=0.05) and rows[c].adhered == 18.0  # located like any jump
    assert rows[c + 2].branch == "C-E" and rows[c + 2].adhered == 3.0
    rows, c = _drive_pull(fold_z=12.3, adhered_past=12.0, moved_past=20.0)
    assert c is None and not any(r.branch in ("jump-off", "front jump") for r in rows)


@pytest.mark.parametrize("locate_solver", ["route", "newton"])
def test_a_jumps_midpoints_start_from_the_branchs_prediction(locate_solver):
    """A bisection midpoint that the route solves starts, as a step does, from the prediction
    through the branch's stable rows (exact on this scripted branch, linear in z), with the last
    stable state as the alternative; one that Newton solves alone (``locate_solver='newton'``
    after Newton's own step) from the last stable state, as Newton's linear predictor needs."""
    from warpgecko.gecko.spatula_pulloff import PulloffConfig, Prediction, _Batch
    from warpgecko.state import State

    sp, reqs = _small_spatula(), []
    cfg = PulloffConfig(du=5.0, predictor_rows=3, locate_solver=locate_solver)
    rows, c = _drive_pull(fold_z=12.3, adhered_past=3.0, moved_past=20.0, cfg=cfg, solver="newton", requests=reqs,
                          sp=sp)
    assert c is not None and rows[c].z == pytest.approx(12.3, abs=cfg.locate_tol)
    mids = [r for r in reqs if r.stop is not None]
    assert len(mids) >= 6 and all(not r.required for r in mids)
    x0, work = sp.model.state().positions(), sp.model.state()
    for r in mids:
        if locate_solver == "newton":
            assert r.newton_only and len(r.guesses) == 1 and isinstance(r.guesses[0], State)
            continue
        pred, last = r.guesses
        assert isinstance(pred, Prediction) and isinstance(last, State) and not r.newton_only
        _Batch(sp.model).assemble([pred], work)
        np.testing.assert_allclose(work.positions(), x0 + 0.1 * r.z, rtol=0, atol=1e-9)
        z_last = float(np.mean(last.positions() - x0)) / 0.1  # the last stable row's clamp displacement
        assert z_last < r.z and z_last <= 12.3


def test_stiff_spatula_releases_where_its_pad_peels():
    """The study's variant 0 (docs/results/study_random): E = 2.31 GPa on the 100 + 10 mesh with
    5 nm steps and the Newton route. Before 2026-12-17 its jump-off went undetected, the pull held
    the tip end-on and reported P_max = 211 nN at u = 329 nm; now the pad is released at
    u = 180 nm (P_max 8.56 nN). 30-50 s on 2 busy cores (the pull only, no push back); the rule
    itself: the test above, in a second."""
    from warpgecko.gecko.presets import spatula_settings
    from warpgecko.gecko.spatula_pulloff import Pulloff, PulloffConfig, summary
    from warpgecko.solvers.route import route_settings, solver_route

    p = SpatulaParams(A_H=0.10299366778992042, E=2.307701226569408, n_pad=100, n_shaft=10)
    sp = build_spatula(p, device="cpu")
    route = route_settings(spatula_settings("fast", n_pad=100, n_shaft=10, du=5.0))
    res = Pulloff(sp, solver_route(sp.scene, **route), PulloffConfig(du=5.0, push_back=False), progress=False).run()
    s = summary(res, sp)
    assert 5.0 < s["P_max_nN"] < 12.0 and s["u_jump_off_nm"] < 200.0
    assert res.rows[res.labels["C"]].adhered > 10.0  # released from the peeled pad, not from the tip corner
    assert all(r.attraction == 0.0 for r in res.rows[res.labels["C"] + 2:res.labels["E"]])


def test_push_back_lands_a_jump_to_contact_that_zips_the_pad_smoothly():
    """A random study's variant (E = 1.52 GPa, 100 + 10 elements, 5 nm steps): the push-back step
    to -104.38 nm crosses the jump-to-contact fold; the relaxation rests at the fold's ghost, Newton
    finds no equilibrium there, and the strict relaxation's pad zips at a steady pace (about 6 nm
    of adhered length per 4000 iterations, residual level near 30) that the "too slow" rule took
    for a stalled decay: NotConverged before 2026-12-17. Now the landing settles and the jump is
    located like any other. About 50 s on 2 busy cores."""
    from warpgecko.gecko.spatula_batch import run_batch

    p = SpatulaParams(A_H=0.10283816750938933, E=1.515062509222642)
    r = run_batch([p], accuracy="fast", n_pad=100, n_shaft=10, du=5.0, progress=False)[0]
    assert r["status"] == "ok", r["reason"]
    assert 100.0 < r["u_jump_to_contact_nm"] < 110.0


def test_the_library_call_takes_the_mesh_of_its_settings(monkeypatch):
    """``multiscale.spatula_pulloff(params, settings)`` builds the spatula on the settings' mesh,
    as ``spatula_batch.run_batch`` does, whatever mesh ``params`` carries (asking for the 'fast'
    preset once ran the paper's 300 + 35 mesh)."""
    from warpgecko.gecko import multiscale
    from warpgecko.gecko.presets import spatula_settings

    built = []

    class Built(Exception):
        pass

    def build(params, device=None):
        built.append(params)
        raise Built

    monkeypatch.setattr(multiscale, "build_spatula", build)
    with pytest.raises(Built):
        multiscale.spatula_pulloff(SpatulaParams(E=3.0), spatula_settings("fast"))
    assert (built[0].n_pad, built[0].n_shaft, built[0].E) == (150, 35, 3.0)


def test_newton_alone_midpoints_need_the_newton_route():
    """``locate_solver='newton'`` with relaxation alone is refused before any solve, naming the fix."""
    from warpgecko.gecko.spatula_pulloff import Pulloff, PulloffConfig
    from warpgecko.solvers.relaxation import Relaxation

    sp = build_spatula(SpatulaParams(n_pad=20, n_shaft=4), device="cpu")
    with pytest.raises(ValueError, match="locate_solver='route'"):
        Pulloff(sp, Relaxation(sp.scene), PulloffConfig(locate_solver="newton"), progress=False).run()

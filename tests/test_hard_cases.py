"""Hard cases (issue 5): the solvers either reach an equilibrium with finite residual and
kinetic-energy histories that end below the tolerance, or report the failure as one.

The soft seta with many releases in one step is test_seta.py's soft pull (3 um steps, each
releasing tens of tips in cascades). The spatula cases use a coarse mesh (40 pad + 8 shaft elements) so that the suite stays fast; its
pad elements (7.5 nm) are far longer than the range of the molecular law, which traps the peeling
front at element boundaries: where two paths reach different adhered equilibria, the test checks
the branch (adhered or released), not the front position.
"""
import numpy as np
import pytest

from warpgecko import NotConverged, Newton, Relaxation
from warpgecko.cantilever import cantilever
from warpgecko.protocol import follow
from warpgecko.gecko.spatula_pulloff import Pulloff
from warpgecko.gecko.spatula import SpatulaParams, build_spatula

COARSE = SpatulaParams(n_pad=40, n_shaft=8)
TOL = 1e-6


def healthy(res, tol=TOL):
    """Finite histories, ending below the tolerance."""
    assert res.converged, res.message
    assert np.isfinite(res.history).all() and np.isfinite(res.kinetic_energy).all()
    assert len(res.kinetic_energy) == len(res.history)
    assert res.history[-1] <= tol and res.max_residual <= tol
    assert np.isfinite(res.state.positions()).all() and np.isfinite(res.state.rotations()).all()


class Spatula:
    """A coarse spatula with relaxation; ``at(z, state)`` solves at clamp displacement z (nm)."""

    def __init__(self, params=COARSE, method="viscous", tol=TOL):
        self.sp = build_spatula(params, device="cpu")
        self.relax = Relaxation(self.sp.scene, method=method, tol=tol)
        self.protocol = Pulloff(self.sp, self.relax, progress=False)

    def at(self, z, state=None):
        ctl = self.protocol.ctl
        ctl.set_displacement((0.0, 0.0, z))
        res = self.relax.solve(self.sp.model.state() if state is None else state, ctl)
        P, adhered, _, gap = self.protocol.measure(res.state) if res.converged else (None, None, None, None)
        return res, P, adhered, gap


@pytest.fixture(scope="module")
def spatula():
    return Spatula()


@pytest.fixture(scope="module")
def zipped(spatula):
    """Jump-to-contact in one 150 nm step (30x the approach step) from the free spatula 10 nm above
    the substrate: the pad hits the substrate and zips."""
    res, P, adhered, gap = spatula.at(-150.0)
    healthy(res)
    return res, P, adhered, gap


def test_jump_to_contact_in_one_step(zipped):
    _, P, adhered, gap = zipped
    assert adhered > 0.25 * COARSE.L_p  # zipped
    assert 0.1 < gap < 0.5  # in contact at about the LJ equilibrium distance, not inside the core


def test_pushed_deep_into_the_substrate(spatula, zipped):
    state, P_prev = zipped[0].state, zipped[1]
    for z in (-300.0, -450.0):  # 150 nm steps, half the spatula height below the substrate
        res, P, adhered, gap = spatula.at(z, state)
        healthy(res)
        assert gap > 0.1  # no interpenetration: every pad point stays above the substrate
        assert P < P_prev  # pushing harder compresses (P < 0 is compression)
        state, P_prev = res.state, P
    assert P_prev < -10.0


@pytest.mark.parametrize("gap0, shift", [(0.05, 0.0), (10.0, -11.0)])
def test_start_inside_the_repulsive_core_or_below_the_substrate(gap0, shift):
    """The pad tip 0.05 nm above the substrate (deep in the d^-9 core, below the regularisation
    distance), or the whole spatula shifted 1 nm below the substrate: the repulsion pushes it out."""
    s = Spatula(COARSE.with_(initial_gap=gap0))
    st = s.sp.model.state()
    x = st.positions()
    x[:, 2] += shift
    st.x.assign(x)
    ctl = s.protocol.ctl
    ctl.set_displacement((0.0, 0.0, shift))  # the clamp where the shifted state has it
    res = s.relax.solve(st, ctl)
    healthy(res)
    assert s.protocol.measure(res.state)[3] > 0.1


def test_large_increments_reach_the_same_branch(spatula, zipped):
    """From the zipped state, pull back 50 nm in 10 steps of 5 nm or in one step (10x), and 450 nm
    in one step (90x), past the jump-off."""
    state = zipped[0].state
    for z in np.arange(-145.0, -99.0, 5.0):
        small, P_small, adh_small, _ = spatula.at(z, state)
        healthy(small)
        state = small.state
    big, P_big, adh_big, _ = spatula.at(-100.0, zipped[0].state)
    healthy(big)
    assert P_small > 0 and P_big > 0 and adh_small > 0 and adh_big > 0  # both adhered, pulling
    off, P_off, adh_off, gap_off = spatula.at(300.0, zipped[0].state)
    healthy(off)
    assert adh_off == 0 and gap_off > 100.0 and abs(P_off) < 1e-3  # released: the jump-off in one step


def test_large_increments_of_a_unique_equilibrium_agree():
    """A cantilever (unique equilibrium) loaded to a large tip force in one step or in 100."""
    c = cantilever(40, tip_force=(0.0, 0.0, 6.0))  # tip deflection about 0.3 L
    relax = Relaxation(c.scene, method="viscous", tol=1e-9)
    one = relax.solve(c.scene.state(), c.model.control())
    healthy(one, 1e-9)
    steps = follow(relax, c.scene.state(), c.model.control(), np.linspace(0.01, 1.0, 100))
    many = steps[-1].state
    assert np.abs(one.state.positions() - many.positions()).max() <= 1e-6 * c.length


@pytest.mark.parametrize("kw, z", [({"E": 2000.0}, -200.0), ({"alpha_sp_deg": 10.0}, -100.0),
                                   ({"alpha_sp_deg": 90.0}, -100.0)])
def test_extreme_valid_parameters(kw, z):
    s = Spatula(COARSE.with_(**kw))
    res, P, adhered, gap = s.at(0.5 * z)
    healthy(res)
    res, P, adhered, gap = s.at(z, res.state)
    healthy(res)
    assert adhered > 0 and gap > 0.1


def test_very_soft_spatula_converges_or_says_it_did_not():
    """E / 1000 (2 MPa, an elastomer): the adhesion stress (0.12 GPa) is 60x the modulus. Relaxation
    must either reach the tolerance or report the failure; it never hands back a non-equilibrium."""
    s = Spatula(COARSE.with_(E=0.002))
    s.relax.max_iter = 200_000
    res, *_ = s.at(-10.0)
    assert np.isfinite(res.history).all() and np.isfinite(res.kinetic_energy).all()
    if res.converged:
        healthy(res)
    else:
        assert res.message and res.max_residual > TOL
        with pytest.raises(NotConverged, match="did not converge"):
            res.require()
        with pytest.raises(NotConverged, match="failed at clamp displacement"):
            s.protocol.solve(-10.0, s.sp.model.state(), "approach")


def test_a_failed_protocol_solve_names_its_u_from_state_b(spatula):
    """A required solve of the protocol that does not converge raises a NotConverged that names its
    clamp displacement from the initial clamp height and, once state B is known, its u from B (the
    CSV's abscissa): a relaxation allowed 4 iterations from the free spatula."""
    from warpgecko.gecko.spatula_pulloff import Request, solve_requests

    sp = spatula.sp
    relax = Relaxation(sp.scene, tol=TOL, max_iter=4, chunk=4)
    for z_B, says in ((None, "(approach)"), (-160.0, "(A-C, u = 10.0000 nm from state B)")):
        req = Request(-150.0, (sp.scene.state(),), "approach" if z_B is None else "A-C", True, 1.0, z_B=z_B)
        row, = solve_requests(sp, relax, [req], sp.scene.state(), sp.scene.control(), spatula.protocol.cfg)
        assert isinstance(row, NotConverged), row
        assert "failed at clamp displacement -150.0000 nm from the initial clamp height " + says in str(row)


def test_float32_is_refused_where_its_round_off_cannot_reach_the_tolerance():
    sp32 = build_spatula(COARSE, dtype="float32", device="cpu")
    with pytest.raises(ValueError, match="round-off floor"):
        Relaxation(sp32.scene, tol=TOL)
    with pytest.raises(ValueError, match="float64"):
        Newton(sp32.scene)
    # where it is offered (a tolerance above its floor) its claim of convergence holds in float64
    c32, c64 = (cantilever(40, tip_force=(0.0, 0.0, 6.0), dtype=d) for d in ("float32", "float64"))
    tol32 = 3 * c32.scene.roundoff_floor()
    r32 = Relaxation(c32.scene, tol=tol32).solve(c32.scene.state(), c32.model.control())
    healthy(r32, tol32)
    st = c64.scene.state()
    st.x.assign(r32.state.positions())
    st.q.assign(r32.state.rotations())
    ctl = c64.model.control()
    assert c64.scene.residual(*c64.scene.evaluate_forces(st, ctl)).max() <= 2 * tol32


def test_a_spatula_softer_by_1e3_cannot_stand_at_the_default_gap_and_says_so():
    """Issue 12: the spatula with E / 1e3 did not converge. At the default initial gap (10 nm) it
    has no free equilibrium: the pad's attraction there (~0.4 nN on its 300 nm x 250 nm) bends the
    soft pad (3 EI / L_p^3 ~ 5e-6 nN/nm) by far more than the gap, so the first solve is a
    jump-to-contact of the whole spatula, whose landing diverges with masses taken far from the
    substrate (docs/benchmarks.md). The relaxation reports that, never an equilibrium; the stiff
    spatula at that gap, and the soft one with the gap beyond its snap distance, stand free."""
    def first_solve(E, gap):
        sp = build_spatula(SpatulaParams(n_pad=30, n_shaft=5, E=E, initial_gap=gap), device="cpu")
        m = sp.model
        res = Relaxation(sp.scene, tol=TOL).solve(m.state(), sp.scene.control())
        return res, float(np.abs(res.state.positions() - m.state().positions()).max())

    soft, moved = first_solve(2e-3, 10.0)
    assert not soft.converged and soft.message and moved > 10.0
    with pytest.raises(Exception, match="did not converge"):
        soft.require()
    for E, gap in ((2.0, 10.0), (2e-3, 200.0)):
        res, moved = first_solve(E, gap)
        assert res.converged, res.message
        assert moved < 0.2 * gap  # the free spatula bends a little towards the substrate

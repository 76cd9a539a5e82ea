"""The spatula tip law (paper section 6, eqs. 30-31): the piecewise polynomial fit, its device
evaluation, and the attach/release state machine."""
import json
from pathlib import Path

import numpy as np
import pytest
import warp as wp

from warpgecko import Material, Model, RodNetwork, Section
from warpgecko.effects.tip_law import TipLawEffect
from warpgecko.gecko.tip_law import TipLaw

DATA = Path(__file__).parent / "data" / "spatula_pulloff_paper.json"


def paper_mesh_law():
    return TipLaw.load(DATA)


def test_fit_reproduces_the_spatula_curve():
    """The paper-mesh spatula curve (300 + 35 elements, tests/data) refitted: each branch's
    largest error, stated in the data, is reproduced and small against P_max."""
    d = json.loads(DATA.read_text())
    u, P, br = (np.array(d["curve"][k]) for k in ("u_nm", "P_nN", "branch"))
    law = TipLaw.from_dict(d["tip_law"])
    pull = br == "A-C"
    ab, bc = pull & (u <= 0), pull & (u >= 0)
    de = (br == "E-D") & (u >= law.u_D) & (u <= law.u_E)
    refit = TipLaw.fit(np.column_stack([u[ab], P[ab]]), np.column_stack([u[bc], P[bc]]),
                       np.column_stack([u[de], P[de]]), law.u_A, law.u_C, law.u_D, law.u_E)
    for name, mask in (("AB", ab), ("BC", bc), ("DE", de)):
        err = np.abs(refit.branch(name, u[mask])[0] - P[mask]).max()
        assert err == pytest.approx(law.fit_error_nN[name], rel=1e-6)
    print("largest fit errors (nN):", refit.fit_error_nN, "P_max", refit.P_max_nN)
    assert refit.fit_error_nN["AB"] < 0.01 * refit.P_max_nN
    assert refit.fit_error_nN["BC"] < 0.03 * refit.P_max_nN
    assert refit.fit_error_nN["DE"] < 0.03 * refit.P_max_nN
    assert refit.attached(0.0)[0] == 0.0 and refit.released(law.u_E)[0] == pytest.approx(0.0, abs=1e-12)


def one_tip(law, z_ref=0.0):
    net = RodNetwork()
    a = net.add_node((0.0, 0.0, 1000.0))
    b = net.add_node((0.0, 0.0, 0.0))
    net.add_edge(a, b, Section.circle(100.0), Material(2.0), d1=(1.0, 0.0, 0.0))
    m = Model(net, device="cpu")
    eff = TipLawEffect(m, [1], [law], z_ref=z_ref)
    st = m.state()
    eff.init_state(st)
    return m, eff, st


def tip_force(m, eff, st, z):
    x = m.host["node_X0"].copy()
    x[1, 2] = z
    st.x.assign(x)
    f = wp.zeros(2, dtype=wp.vec3d)
    t = wp.zeros(1, dtype=wp.vec3d)
    eff.apply(st, m.control(), f, t)
    return f.numpy()[1], eff.energy(st, m.control())[0]


def test_device_law_matches_the_fit_with_its_energy_and_tangent():
    law = paper_mesh_law()
    m, eff, st = one_tip(law)
    zs = np.concatenate([np.linspace(law.u_A - 20, law.u_C + 20, 37), [0.0, law.u_C - 1e-3]])
    for z in zs:
        f, W = tip_force(m, eff, st, z)
        P, dP = law.attached(z)
        assert f[2] == pytest.approx(-P, abs=1e-9 * law.P_max_nN) and f[0] == 0.0 and f[1] == 0.0
        h = 1e-4
        Wp, Wm = tip_force(m, eff, st, z + h)[1], tip_force(m, eff, st, z - h)[1]
        assert -(Wp - Wm) / (2 * h) == pytest.approx(f[2], abs=1e-6 * law.P_max_nN)  # f = -dW/dz
    tip_force(m, eff, st, 40.0)  # the tangent: P'(u) e_z (x) e_z (eq. 31), by Warp's adjoint
    J = -eff.stencils()[0].local_stiffness(st).numpy()[:3]  # d f / d x for the tip (K = -J)
    assert J[2, 2] == pytest.approx(-law.attached(40.0)[1], rel=1e-9)
    assert np.abs(J - np.diag([0, 0, J[2, 2]])).max() == 0.0


def test_state_machine_release_past_C_and_reattach_past_D():
    law = paper_mesh_law()
    m, eff, st = one_tip(law)
    tip_force(m, eff, st, law.u_C - 1.0)
    assert eff.update_events(st) == 0 and eff.attached(st)[0]
    f, _ = tip_force(m, eff, st, law.u_C + 5.0)  # pulled past C: pending release, holds P(u_C)
    assert f[2] == pytest.approx(-law.attached(law.u_C)[0])
    assert eff.update_events(st) == 1 and not eff.attached(st)[0]
    f, _ = tip_force(m, eff, st, law.u_C + 5.0)  # now on D-E
    assert f[2] == pytest.approx(-law.released(law.u_C + 5.0)[0], abs=1e-9)
    f, _ = tip_force(m, eff, st, law.u_E + 50.0)
    assert f[2] == 0.0 and eff.update_events(st) == 0
    tip_force(m, eff, st, law.u_D + 1.0)  # pushed back, above D: still released
    assert eff.update_events(st) == 0 and not eff.attached(st)[0]
    tip_force(m, eff, st, law.u_D - 1.0)  # past D: re-attaches
    assert eff.update_events(st) == 1 and eff.attached(st)[0]
    f, _ = tip_force(m, eff, st, law.u_D - 1.0)
    assert f[2] == pytest.approx(-law.attached(law.u_D - 1.0)[0])

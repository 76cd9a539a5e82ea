"""The Lennard-Jones pad law (eqs. 8, 19-21) and the pad adhesion effect."""
import numpy as np
import pytest

from warpgecko import Clamp, Elasticity, Material, Model, RodNetwork, Scene, Section, so3
from warpgecko.effects.adhesion import PadAdhesion
from warpgecko.gecko.lennard_jones import body_force, equilibrium_gap, max_attraction, traction, traction_integral

H, W, L0 = 10.0, 200.0, 2.0


def test_lj_law_identities():
    r0 = 0.4
    assert traction(equilibrium_gap(r0)) == pytest.approx(0.0, abs=1e-14)
    assert equilibrium_gap(r0) == pytest.approx(0.2547, abs=1e-4)
    d = np.linspace(0.22, 3.0, 400)
    eps = 1e-6
    dT = (traction(d + eps) - traction(d - eps)) / (2 * eps)
    np.testing.assert_allclose(dT, -body_force(d), rtol=1e-6, atol=1e-9)
    dU = (traction_integral(d + eps) - traction_integral(d - eps)) / (2 * eps)
    np.testing.assert_allclose(dU, traction(d), rtol=1e-6, atol=1e-9)
    Tmax, dmax = max_attraction()
    assert dmax == pytest.approx(0.3059, abs=1e-4) and Tmax == pytest.approx(0.1236, abs=1e-4)
    assert -traction(dmax) == pytest.approx(Tmax, rel=1e-12)
    assert -traction(1.8) < 0.01 * Tmax  # the paper's release distance


def one_element(variant="consistent", quadrature="exact", n_gauss=2):
    net = RodNetwork()
    a = net.add_node((0.0, 0.0, 5.0))
    b = net.add_node((L0, 0.0, 5.0))
    e = net.add_edge(a, b, Section.rectangle(H, W), Material(2.0), d1=(0.0, 0.0, 1.0))
    net.add_boundary_frame(e)
    m = Model(net, device="cpu")
    adh = PadAdhesion(m, [0], [[0.0, L0]], lambda S: np.full_like(S, W), H, variant=variant, quadrature=quadrature,
                      n_gauss=n_gauss)
    return m, adh


def place(m, zi, zj, c, xj=L0):
    st = m.state()
    st.x.assign(np.array([[0.0, 0.0, zi], [xj, 0.0, zj]]))
    R = so3.quat_from_rotvec(np.array([0.0, np.arccos(np.clip(c, -1, 1)), 0.0]))  # turn d1 = z about y
    st.q.assign(so3.quat_mul(np.broadcast_to(R, (m.n_frames, 4)), m.host["frame_q0"]))
    return st


def brute_force(zi, zj, c, n=4001, d_c=0.5 * 15 ** (-1 / 6) * 0.4):
    xi = (np.arange(n) + 0.5) / n
    zeta = ((np.arange(n) + 0.5) / n - 0.5) * H
    z = zi + (zj - zi) * xi[:, None] + zeta[None, :] * c
    return W * L0 * H * traction(z, d_c=d_c).mean()


@pytest.mark.parametrize("zi, zj, c", [
    (5.30, 5.30, 1.0),  # flat, adhered
    (5.30, 5.30 + 1e-7, 0.999),  # nearly flat: Taylor branch
    (5.45, 6.30, 0.97),  # peeling
    (0.70, 2.60, 0.0),  # vertical element standing on its end: the c -> 0 limit
    (0.70, 2.60, 1e-9),
    (0.10, 3.00, 0.02),  # nearly vertical, tip pushed below d_c (regularised)
    (4.90, 5.05, 1.0),  # bottom face inside the repulsive wall
])
def test_exact_element_integral_matches_brute_force(zi, zj, c):
    m, adh = one_element()
    st = place(m, zi, zj, c)
    E = adh.stencils()[0].energies(st)[0]
    ref = brute_force(zi, zj, c)
    assert np.isfinite(E)
    assert E == pytest.approx(ref, rel=2e-4, abs=1e-6 * abs(ref) + 1e-9)


def test_cos_alpha_to_zero_limit_is_continuous():
    """Pi(c) -> w L0 h <T> over the element as c -> 0, with no 0/0 (paper eqs. 17-20 divide by cos)."""
    m, adh = one_element()
    vals = [adh.stencils()[0].energies(place(m, 0.7, 2.6, c))[0] for c in (1e-2, 1e-4, 1e-8, 0.0)]
    assert np.all(np.isfinite(vals))
    assert abs(vals[1] - vals[3]) < 1e-6 * abs(vals[3])
    assert abs(vals[2] - vals[3]) < 1e-10 * abs(vals[3])
    m, adh = one_element(quadrature="gauss")
    vals = [adh.stencils()[0].energies(place(m, 0.7, 2.6, c))[0] for c in (1e-4, 1e-8, 0.0)]
    assert np.all(np.isfinite(vals)) and abs(vals[1] - vals[2]) < 1e-9 * abs(vals[2])


def spatula_like(variant, quadrature, n=6):
    """A short pad of n elements lying at ~0.3 nm over the substrate, clamped at one end."""
    net = RodNetwork()
    pts = np.column_stack([np.linspace(0, n * L0, n + 1), np.zeros(n + 1), np.full(n + 1, 0.3 + 0.5 * H)])
    edges = net.add_polyline(pts, Section.rectangle(H, W), Material(2.0), d1=(0.0, 0.0, 1.0))
    bf = net.add_boundary_frame(edges[-1])
    m = Model(net, device="cpu")
    S = np.column_stack([np.arange(n) * L0, np.arange(1, n + 1) * L0])
    adh = PadAdhesion(m, np.arange(n), S, lambda s: W - 5.0 * s, H, variant=variant, quadrature=quadrature)
    sc = Scene(m, [Elasticity(m), adh], [Clamp(m, nodes=[n], frames=[bf])], force_scale=1.0, length_scale=10.0)
    return sc, adh


@pytest.mark.parametrize("quadrature", ["exact", "gauss"])
def test_consistent_forces_and_moments_are_minus_energy_gradient(quadrature, rng):
    sc, adh = spatula_like("consistent", quadrature)
    m, ctl = sc.model, sc.model.control()
    st = m.state()
    x0 = m.host["node_X0"] + np.column_stack([rng.normal(0, 0.3, m.n_nodes), np.zeros(m.n_nodes),
                                              rng.normal(0, 0.08, m.n_nodes)])
    q0 = so3.quat_mul(so3.quat_from_rotvec(np.column_stack([np.zeros(m.n_frames), rng.normal(0, 0.05, m.n_frames),
                                                            np.zeros(m.n_frames)])), m.host["frame_q0"])
    st.x.assign(x0)
    st.q.assign(q0)
    import warp as wp
    fa = wp.zeros(m.n_nodes, dtype=wp.vec3d)
    ta = wp.zeros(m.n_frames, dtype=wp.vec3d)
    adh.apply(st, ctl, fa, ta)
    g = np.concatenate([fa.numpy().ravel(), ta.numpy().ravel()])
    assert np.abs(ta.numpy()).max() > 1e-3  # the moment from the orientation is there
    fd = np.zeros_like(g)
    for dof in range(m.n_dofs):
        x, q = x0.copy(), q0.copy()
        e = []
        for s in (+1, -1):
            x, q = x0.copy(), q0.copy()
            if dof < 3 * m.n_nodes:
                x.reshape(-1)[dof] += s * 1e-6
            else:
                k, c = divmod(dof - 3 * m.n_nodes, 3)
                r = np.zeros(3)
                r[c] = s * 1e-7
                q[k] = so3.quat_mul(so3.quat_from_rotvec(r), q0[k])
            st.x.assign(x)
            st.q.assign(q)
            e.append(adh.energy(st, ctl).sum())
        fd[dof] = -(e[0] - e[1]) / (2e-6 if dof < 3 * m.n_nodes else 2e-7)
    assert np.abs(fd - g).max() <= 1e-5 * np.abs(g).max()


def test_paper_variant_is_the_force_at_fixed_inclination():
    """'paper': the normal force of eqs. 18/20 (the consistent force without the moment), no
    energy (non-conservative), and a tangent with the position columns only (eqs. 25-29)."""
    scp, adp = spatula_like("paper", "exact")
    scc, adc = spatula_like("consistent", "exact")
    m, ctl = scp.model, scp.model.control()
    st = m.state()
    x = m.host["node_X0"].copy()
    x[:, 2] += np.linspace(0.0, 0.8, m.n_nodes)
    st.x.assign(x)
    import warp as wp
    out = []
    for ad in (adp, adc):
        fa, ta = wp.zeros(m.n_nodes, dtype=wp.vec3d), wp.zeros(m.n_frames, dtype=wp.vec3d)
        ad.apply(st, ctl, fa, ta)
        out.append((fa.numpy(), ta.numpy()))
    np.testing.assert_allclose(out[0][0], out[1][0], rtol=1e-13, atol=1e-15)
    assert np.abs(out[0][1]).max() == 0.0 and np.abs(out[1][1]).max() > 0.0
    assert adp.energy(st, ctl) is None
    assert adp.stencils()[0].columns == (0, 1)


def test_attraction_is_a_per_copy_activation_of_the_control():
    """The jump-off's switch travels in the Control, per copy: a batch whose copies have attraction
    1 and 0 gives each copy the forces and the tangent of a single copy with its own value; a
    Control without the activation (``Model.control()``) means the full law."""
    from warpgecko.gecko.spatula import SpatulaParams, build_spatula
    from warpgecko.solvers.tangent import stiffness

    params = SpatulaParams(n_pad=20, n_shaft=4)

    def near(sc):  # the straight spatula moved down rigidly: its tip corner 0.4 nm above z = 0
        st = sc.state()
        x = st.positions()
        x[:, 2] -= params.initial_gap - 0.4
        st.x.assign(x)
        return st

    batch = build_spatula(params, copies=2, device="cpu").scene
    ctl = batch.control()
    assert ctl.activation("attraction").tolist() == [1.0, 1.0]
    ctl.set_activation("attraction", [1.0, 0.0])
    st = near(batch)
    f = batch.evaluate_forces(st, ctl)[0].numpy().copy()
    K = stiffness(batch, st, True, ctl).toarray()
    n = batch.model.n_nodes // 2
    one = build_spatula(params, device="cpu").scene
    s1 = near(one)
    for c, value in enumerate((1.0, 0.0)):
        c1 = one.control()
        c1.set_activation("attraction", value)
        f1 = one.evaluate_forces(s1, c1)[0].numpy()
        np.testing.assert_allclose(f[c * n:(c + 1) * n], f1, rtol=1e-12, atol=1e-14)
        K1 = stiffness(one, s1, True, c1).toarray()
        rows = np.r_[3 * c * n:3 * (c + 1) * n]  # the node rows of copy c
        np.testing.assert_allclose(K[np.ix_(rows, rows)], K1[:3 * n, :3 * n], rtol=1e-12, atol=1e-12)
    assert np.abs(f[:n] - f[n:]).max() > 1e-3  # the attraction matters here
    f_default = one.evaluate_forces(s1, one.model.control())[0].numpy()
    c1 = one.control()
    np.testing.assert_array_equal(f_default, one.evaluate_forces(s1, c1)[0].numpy())
    with pytest.raises(ValueError, match="no activation 'glue'"):
        c1.set_activation("glue", 1.0)

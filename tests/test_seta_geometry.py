"""The seta model of paper section 2.2 (eqs. 1-2, tables 1-2), its soft variant (section 6) and the
built rod network (topology, reference shape stress-free). Construction: shared/NOTES.md,
"Seta geometry"."""
import numpy as np
import pytest

from warpgecko import Clamp, Elasticity, Scene
from warpgecko.gecko.seta import SetaParams, branches, branching_points, build_seta, front_halfwidth, geometry_report, \
    side_interval


@pytest.fixture(scope="module")
def seta():
    return build_seta(device="cpu")


def test_counts(seta):
    r, net = seta.report, seta.network
    assert (r["n_branches"], r["n_tips"], r["n_elements"]) == (341, 256, 1705)
    assert np.bincount(seta.branch_level).tolist() == [1, 4, 16, 64, 256]
    assert net.n_edges == 1705 and net.n_nodes == 1706  # the top node + 5 per branch
    assert net.n_frames == 1706  # one per edge + the boundary frame at the top
    assert net.n_hinges == 341 * 4 + 340 + 1  # along branches, at junctions, the boundary half hinge
    assert seta.branch_edges.shape == (341, 5)
    assert np.bincount(seta.edge_branch).tolist() == [5] * 341


def test_lengths_against_paper_and_notes(seta):
    r = seta.report
    print(f"L_se side view {r['L_se_um']:.4f} um, 3D {r['L_se_3d_um']:.4f} um, L_sh {r['L_sh_um']:.4f} um")
    assert r["L_se_um"] == pytest.approx(93.26, abs=0.05)  # paper section 2.4 and NOTES
    assert r["L_se_3d_um"] == pytest.approx(93.47, abs=0.05)  # NOTES: the farthest tip lies off the X-Z plane
    # NOTES: the construction gives about 75.8 um, not the paper's L_sh = 64.84 um (unresolved).
    assert r["L_sh_um"] == pytest.approx(75.8, abs=0.1)


def test_tips_form_16x16_grid_at_z0(seta):
    p, X = seta.params, seta.model.host["node_X0"]
    tips = X[seta.tip_nodes[0]]
    assert np.all(tips[:, 2] == 0.0)
    mid = (np.arange(16) + 0.5) / 16
    xs = 0.5 * p.D0 + mid * p.D0  # between C1 = 0.5 D0 and 1.5 D0 at Z = 0 (eq. 1)
    ys = -0.5 * p.D0 + mid * p.D0  # between -C3 and C3 at Z = 0 (eq. 2)
    grid = tips.reshape(16, 16, 3)  # tip t = 16 a + b
    np.testing.assert_allclose(grid[:, :, 0], np.broadcast_to(xs[:, None], (16, 16)), rtol=1e-14)
    np.testing.assert_allclose(grid[:, :, 1], np.broadcast_to(ys[None, :], (16, 16)), rtol=1e-14, atol=1e-9)
    assert sorted(seta.branch_tip[seta.branch_tip >= 0].tolist()) == list(range(256))


def test_branching_points_lie_on_the_construction():
    p = SetaParams()
    pts = branching_points(p)
    H = p.heights()
    top = pts[0][0, 0]
    np.testing.assert_allclose(top, [0.5 * sum(side_interval(p, H[0])), 0.0, H[0]])
    for i in range(1, 5):
        g = pts[i]
        n = 2 ** (i - 1)
        assert g.shape == (n, n, 3) and np.all(g[..., 2] == H[i])
        x_in, x_out = side_interval(p, H[i])
        y = front_halfwidth(p, H[i])
        # midpoints of n equal parts: first and last half a part inside the bounds
        np.testing.assert_allclose(g[0, 0, :2], [x_in + (x_out - x_in) / (2 * n), -y + y / n])
        np.testing.assert_allclose(g[-1, -1, :2], [x_out - (x_out - x_in) / (2 * n), y - y / n])
    # eq. (1) on the bounds: X^2/C1^2 - Z^2/C2^2 = 1
    t = np.tan(np.radians(p.alpha_se_deg))
    for C1, X in zip((0.5 * p.D0, 1.5 * p.D0), side_interval(p, H)):
        np.testing.assert_allclose(X**2 / C1**2 - H**2 / (C1 * t) ** 2, 1.0, rtol=1e-12)
    # eq. (2): Z/C4 = C3/|Y| - 1
    np.testing.assert_allclose(H / (0.4 * p.D0), 0.5 * p.D0 / front_halfwidth(p, H) - 1.0, rtol=1e-12)


def test_parent_chains_reach_the_top(seta):
    X = seta.network.arrays()
    ei, ej = X["edge_i"], X["edge_j"]
    top = seta.top_nodes[0]
    for k in np.flatnonzero(seta.branch_tip >= 0):
        chain = [k]
        while seta.branch_parent[chain[-1]] >= 0:
            chain.append(seta.branch_parent[chain[-1]])
        assert len(chain) == 5
        assert [seta.branch_level[c] for c in chain] == [4, 3, 2, 1, 0]
        for child, par in zip(chain[:-1], chain[1:]):  # a child starts where its parent ends
            assert ei[seta.branch_edges[child, 0]] == ej[seta.branch_edges[par, -1]]
        assert ei[seta.branch_edges[chain[-1], 0]] == top
        assert ej[seta.branch_edges[k, -1]] == seta.tip_nodes[0, seta.branch_tip[k]]
    assert np.bincount(seta.branch_parent[seta.branch_parent >= 0]).tolist() == [4] * 85  # levels 0-3 split in four
    # edges of a branch are consecutive along it
    for k in range(341):
        e = seta.branch_edges[k]
        assert np.all(ej[e[:-1]] == ei[e[1:]])


def test_heights_and_radii_table1(seta):
    r = seta.report
    eta, g = 2.417, 40**0.25
    np.testing.assert_allclose(r["H_nm"], [49140.0, eta**3 * 670, eta**2 * 670, eta * 670, 670.0], rtol=1e-14)
    np.testing.assert_allclose(r["R_nm"], [g**4 * 50, g**3 * 50, g**2 * 50, g * 50, 50.0], rtol=1e-14)
    assert r["R_nm"][0] == pytest.approx(2000.0, rel=1e-14)  # defaults: R_0 = gamma^4 R_sp = R_sh
    assert r["R_sh_over_gamma4_R_sp"] == pytest.approx(1.0, rel=1e-14)
    # each edge's section has diameter 2 R_i of its level (A = pi R^2)
    A = seta.network.arrays()["edge_A"]
    np.testing.assert_allclose(A, np.pi * r["R_nm"][seta.edge_level] ** 2, rtol=1e-14)
    # branch end heights
    X = seta.model.host["node_X0"]
    ej = seta.model.host["edge_j"]
    Hlow = np.append(r["H_nm"][1:], 0.0)
    np.testing.assert_allclose(X[ej[seta.branch_edges[:, -1]], 2], Hlow[seta.branch_level], rtol=1e-14)


def test_soft_variant():
    p, s = SetaParams(), SetaParams().soft()
    assert (s.D0, s.H0, s.H_sp) == pytest.approx((1.5 * p.D0, 1.5 * p.H0, 1.5 * p.H_sp))
    assert (s.R_sh, s.R_sp, s.E) == pytest.approx((p.R_sh / 1.5, p.R_sp / 1.5, p.E / 1.5))
    np.testing.assert_allclose(s.heights(), 1.5 * p.heights(), rtol=1e-14)
    np.testing.assert_allclose(s.radii(), p.radii() / 1.5, rtol=1e-14)
    rp, rs = geometry_report(p), geometry_report(s)
    for k in ("L_se_um", "L_se_3d_um", "L_sh_um"):  # the whole shape scales by 1.5
        assert rs[k] == pytest.approx(1.5 * rp[k], rel=1e-12)
    np.testing.assert_allclose(branches(s).end, 1.5 * branches(p).end, rtol=1e-12, atol=1e-9)
    # lateral stiffness of the shaft ~ E R^4 / L^3 drops by 1.5^8 = 25.6 (section 6)
    k = lambda q, r: q.E * q.radii()[0] ** 4 / r["L_sh_um"] ** 3
    assert k(p, rp) / k(s, rs) == pytest.approx(1.5**8, rel=1e-12)
    assert 1.5**8 == pytest.approx(25.6, abs=0.05)


@pytest.mark.parametrize("field, value", [
    ("H0", -1.0), ("H0", 5000.0), ("D0", 0.0), ("alpha_se_deg", 0.0), ("alpha_se_deg", 90.0), ("R_sh", -2.0),
    ("R_sp", 0.0), ("eta", 1.0), ("gamma", 0.0), ("H_sp", -670.0), ("E", 0.0), ("nu", 0.5), ("n_per_branch", 0),
    ("n_per_branch", 2.5), ("H0", float("nan")),
])
def test_bad_parameters_name_themselves(field, value):
    with pytest.raises(ValueError, match=field):
        SetaParams(**{field: value})


def test_bad_builder_arguments():
    with pytest.raises(ValueError, match="copies"):
        build_seta(copies=0, device="cpu")
    with pytest.raises(ValueError, match="params"):
        build_seta(params={"H0": 1.0}, device="cpu")


def test_copies_use_global_indices():
    s = build_seta(SetaParams(n_per_branch=1), copies=3, device="cpu")
    nn, nf = s.network.n_nodes, s.network.n_frames
    assert s.network.n_edges == 341
    assert s.top_nodes.tolist() == [0, nn, 2 * nn] and s.top_frames.tolist() == [nf - 1 + c * nf for c in range(3)]
    X = s.model.host["node_X0"]
    assert s.tip_nodes.shape == (3, 256)
    np.testing.assert_array_equal(X[s.tip_nodes[2]], X[s.tip_nodes[0]])
    assert np.all(s.model.host["node_copy"][s.tip_nodes[1]] == 1)
    assert s.model.host["frame_edge"][s.top_frames[1]] == -1  # a boundary frame


def test_d1_is_global_y_projected(seta):
    from warpgecko import so3
    h = seta.network.arrays()
    Rm = so3.matrix_from_quat(h["frame_q0"][h["edge_frame"]])
    d = h["node_X0"][h["edge_j"]] - h["node_X0"][h["edge_i"]]
    d3 = d / np.linalg.norm(d, axis=1)[:, None]
    y = np.array([0.0, 1.0, 0.0]) - d3[:, 1:2] * d3
    np.testing.assert_allclose(Rm[:, :, 2], d3, atol=1e-12)
    np.testing.assert_allclose(Rm[:, :, 0], y / np.linalg.norm(y, axis=1)[:, None], atol=1e-12)


def test_reference_shape_is_stress_free(seta):
    m = seta.model
    clamp = Clamp(m, nodes=seta.top_nodes, frames=seta.top_frames)
    # the top node sits ~1e5 nm from the origin: the Scene's rigid-body check must still accept it
    scene = Scene(m, [Elasticity(m)], [clamp], force_scale=1.0, length_scale=1e3)
    f, tau = scene.evaluate_forces(m.state(), m.control())
    EA = m.host["edge_Cs"][:, 2].max()
    L = m.host["edge_L0"].max()
    assert np.abs(f.numpy()).max() < 1e-12 * EA
    print(f"max |f| = {np.abs(f.numpy()).max():.3g} nN, max |tau| = {np.abs(tau.numpy()).max():.3g} aJ, EA = {EA:.3g} nN")
    assert np.abs(tau.numpy()).max() < 1e-12 * EA * L

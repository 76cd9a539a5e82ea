"""The relaxation's fictitious masses (solvers.masses): either kind keeps the central-difference
step stable (the spectral radius of M^-1 K_ff at most 1/c = 4 / safety, the exact tangent of the
state they were taken at) without being loose, the blocks are symmetric positive definite with
bounded anisotropy and their stored inverses, the diagonal kind is Underwood's c k_i I, a refresh
of some copies leaves the others' masses, and both kinds relax to the same equilibrium."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla
import warp as wp

from test_tangent import NAMES, _cantilevers, case
from warpgecko.gecko.spatula import SpatulaParams, build_spatula
from warpgecko.kernels.masses import REL_FLOOR
from warpgecko.solvers.masses import DEFAULT, KINDS, REFRESH, FictitiousMasses
from warpgecko.solvers.relaxation import WINDOW, Relaxation
from warpgecko.solvers.tangent import free_dofs, gershgorin_masses, stiffness

SAFETY = 1.0  # c = 1/4: stable where the spectral radius of M^-1 K stays <= 4


def _refreshed(scene, state, kind, mask=None, safety=SAFETY):
    B = scene.model.n_copies
    fm = FictitiousMasses(scene, kind)
    fm.refresh(state, scene.control(), np.full(B, safety), np.ones(B, bool) if mask is None else mask)
    return fm


def _radius(scene, state, fm) -> float:
    """Spectral radius of M^-1 K_ff (exact tangent), M from ``fm``."""
    free, _ = free_dofs(scene)
    K = stiffness(scene, state, exact=True).tocsr()[free][:, free]
    Minv = sp.block_diag(list(fm.inv_mass.numpy().astype(float))).tocsr()[free][:, free]
    return float(abs(sla.eigs(Minv @ K, k=1, which="LM", return_eigenvectors=False)[0]))


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", NAMES)
def test_masses_keep_the_step_stable_and_are_not_loose(name, kind):
    scene, state = case(name)
    r = _radius(scene, state, _refreshed(scene, state, kind))
    assert r <= 4.0 / SAFETY * (1.0 + 1e-9)
    assert r >= 0.5 * 4.0 / SAFETY  # the bound is within a factor of 2 of the true radius


@pytest.mark.parametrize("name", NAMES)
def test_blocks_are_positive_definite_with_their_inverses(name):
    scene, state = case(name)
    fm = _refreshed(scene, state, "blocks")
    free = np.concatenate([scene.node_free, scene.frame_free]) != 0
    M, Minv = fm.mass.numpy()[free].astype(float), fm.inv_mass.numpy()[free].astype(float)
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), rtol=0, atol=1e-12 * np.abs(M).max())
    w = np.linalg.eigvalsh(M)
    assert w.min() > 0 and np.all(w[:, 0] >= REL_FLOOR * w[:, -1] * (1 - 1e-9))
    eye = np.broadcast_to(np.eye(3), M.shape)
    np.testing.assert_allclose(M @ Minv, eye, rtol=0, atol=1e-9)
    assert np.any(w[:, 0] < 0.99 * w[:, -1])  # not the diagonal kind: the blocks take directions apart


def test_the_diagonal_masses_are_the_default():
    scene, _ = case("cantilever")
    assert DEFAULT == "diagonal" and Relaxation(scene).mass_kind == "diagonal"
    assert Relaxation(scene, masses="blocks").mass_kind == "blocks"


@pytest.mark.parametrize("name", ["tree", "spatula-paper"])
def test_diagonal_masses_are_underwoods(name):
    """'diagonal': M_i = c k_i I with k_i the Gershgorin stiffness, which is also the measures'."""
    scene, state = case(name)
    m = scene.model
    fm = _refreshed(scene, state, "diagonal", safety=1.2)
    nka, fka = wp.zeros(m.n_nodes, dtype=m.dtype), wp.zeros(m.n_frames, dtype=m.dtype)
    gershgorin_masses(scene, state, nka, fka, safety=4.0)
    k = np.concatenate([nka.numpy(), fka.numpy()])
    np.testing.assert_array_equal(fm.stiff.numpy(), k)
    np.testing.assert_allclose(fm.mass.numpy(), 0.3 * k[:, None, None] * np.eye(3), rtol=1e-15, atol=0)
    np.testing.assert_allclose(fm.inv_mass.numpy(), np.eye(3) / (0.3 * k[:, None, None]), rtol=1e-15, atol=0)


@pytest.mark.parametrize("name", ["tree", "spatula-paper", "seta"])
def test_the_block_bounds_are_the_block_rows_spectral_norms(name):
    """rho_i (the closed-form spectral norms of kernels.masses) equals sum_j ||A_i^-1/2 K_ij
    A_j^-1/2||_2 over the free columns, computed by numpy's SVD from the same blocks."""
    scene, state = case(name)
    fm = _refreshed(scene, state, "blocks")
    blocks = fm._pattern.assemble(state, exact=True, control=scene.control()).numpy().reshape(-1, 3, 3)
    root, free = fm._root.numpy().astype(float), fm._free.numpy() != 0
    indptr, indices = fm._indptr.numpy(), fm._indices.numpy()
    ref = np.array([sum(np.linalg.norm(root[i] @ blocks[k] @ root[indices[k]], 2)
                        for k in range(indptr[i], indptr[i + 1]) if free[indices[k]]) if free[i] else 0.0
                    for i in range(len(root))])
    np.testing.assert_allclose(fm._rho.numpy()[free], ref[free], rtol=1e-8, atol=0)


@pytest.mark.parametrize("kind", KINDS)
def test_a_refresh_of_some_copies_keeps_the_others(kind):
    """Copy 1's masses refreshed at a new state equal those of the copy alone at that state;
    copy 0's stay as they were."""
    scene, state = _cantilevers((2.0, 0.5))
    m = scene.model
    fm = _refreshed(scene, state, kind)
    before = fm.mass.numpy().copy()
    bent = state.copy()
    x = bent.x.numpy()
    x[:, 2] += 3e-4 * x[:, 0] ** 2
    bent.x.assign(x)
    fm.refresh(bent, scene.control().for_copies(np.array([False, True])), np.full(2, SAFETY), np.array([False, True]))
    one, _ = _cantilevers((0.5,))
    one_state = one.state()
    one_state.x.assign(x[m.host["node_copy"] == 1])
    alone = _refreshed(one, one_state, kind).mass.numpy()
    groups = np.concatenate([m.host["node_copy"], m.host["frame_copy"]])
    np.testing.assert_array_equal(fm.mass.numpy()[groups == 0], before[groups == 0])
    np.testing.assert_allclose(fm.mass.numpy()[groups == 1], alone, rtol=1e-13, atol=0)
    assert not np.allclose(fm.mass.numpy()[groups == 1], before[groups == 1])


def test_both_kinds_relax_to_the_same_equilibrium():
    """The coarse spatula lowered 1 nm onto the substrate (its pad zips on): both kinds converge, to
    positions that agree within the tolerances' displacement scale."""
    sp_ = build_spatula(SpatulaParams(n_pad=20, n_shaft=4))
    ctl = sp_.scene.control()
    ctl.set_displacement((0.0, 0.0, -1.0))
    out = {}
    for kind in KINDS:
        res = Relaxation(sp_.scene, tol=1e-8, masses=kind).solve(sp_.scene.state(), ctl)
        assert res.converged, res.message
        out[kind] = res.state.x.numpy()
    assert np.abs(out["blocks"] - out["diagonal"]).max() <= 1e-6 * sp_.params.L_sp


@pytest.mark.parametrize("method", ["viscous", "kinetic", "fire"])
@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_is_refreshed_at_its_own_interval(kind, method):
    """Left out, the chunk (the iterations between mass refreshes) is the kind's for viscous
    damping, which keeps its motion across a refresh, and the longest for the methods that restart
    from rest at each one; the give-up window spans WINDOW iterations whatever the chunk; given,
    both are kept."""
    scene, _ = case("cantilever")
    r = Relaxation(scene, masses=kind, method=method)
    assert r.chunk == (REFRESH[kind] if method == "viscous" else max(REFRESH.values()))
    assert r.window * r.chunk == WINDOW
    r = Relaxation(scene, masses=kind, method=method, chunk=400, window=5)
    assert (r.chunk, r.window) == (400, 5)
    assert REFRESH["blocks"] < REFRESH["diagonal"]  # the tight blocks go stale sooner


def test_the_presets_know_the_kinds():
    from warpgecko.gecko.presets import spatula_preset, spatula_settings

    assert spatula_preset("default")["masses"] == DEFAULT
    assert [spatula_settings("fast", masses=k)["masses"] for k in KINDS] == list(KINDS)
    with pytest.raises(ValueError, match="masses"):
        spatula_settings("fast", masses="lumped")

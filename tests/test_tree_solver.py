"""The O(n) tree elimination (``solvers.linear``, ``kernels.tree_solve``) against scipy's sparse LU.

The reference is the solution refined in extended precision (SuperLU plus iterative refinement with
residuals in np.longdouble). On these unscaled tangents (nN/nm beside aJ/rad, condition numbers
1e8 to 1e13) spsolve itself is off by 1e-13 (cantilever) to 2e-10 (seta), and the two solvers'
errors are of the same order (either is the smaller in some cases), so "equal to spsolve to 1e-12"
is asserted where both are that accurate (the cantilever); everywhere the tree solution must be
backward stable (componentwise backward error <= 1e-13, a property any error in the elimination
would break by orders of magnitude) and as accurate as spsolve (within 1e-11 of the reference, or
3 times spsolve's own error where that is larger).
"""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import warp as wp

from helpers import branched_network, branched_scene
from test_tangent import NAMES, case, strained
from warpgecko import Clamp, Elasticity, Material, Model, Newton, PointLoad, RodNetwork, Scene, Section
from warpgecko.cantilever import cantilever
from warpgecko.solvers.linear import LinearSolver, NotATree, TreeSolver
from warpgecko.solvers.tangent import group_copy, stiffness, tangent_pattern


def refined(A, b):
    """x with A x = b to ~eps: SuperLU plus iterative refinement with residuals in longdouble."""
    lu = spla.splu(sp.csc_matrix(A))
    x = lu.solve(b)
    Al = A.toarray().astype(np.longdouble)
    for _ in range(4):
        x = x + lu.solve((b.astype(np.longdouble) - Al @ x.astype(np.longdouble)).astype(np.float64))
    return x


def free_block(scene, K, free):
    return sp.csr_matrix(K)[free][:, free]


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize("exact", [False, True])
@pytest.mark.parametrize("name", NAMES)
def test_tree_solve_matches_sparse_lu(name, exact):
    scene, state = case(name)
    lin = LinearSolver(scene)
    assert lin.method == "tree"
    K = stiffness(scene, state, exact)
    A = free_block(scene, K, lin.free)
    f, tau = scene.evaluate_forces(state, scene.model.control())
    g = np.concatenate([f.numpy().ravel(), tau.numpy().ravel()])[lin.free]
    rng = np.random.default_rng(5)
    for b in (g, rng.normal(size=len(lin.free))):  # Newton's right-hand side, and a generic one
        x_tree = lin.solve(K, b)
        x_lu = spla.spsolve(A.tocsc(), b)
        x_ref = refined(A, b)
        backward = (np.abs(A @ x_tree - b) / (abs(A) @ np.abs(x_tree) + np.abs(b))).max()
        assert backward <= 1e-13
        err_lu, err_tree = rel(x_lu, x_ref), rel(x_tree, x_ref)
        assert err_tree <= max(1e-11, 3.0 * err_lu)
        if name == "cantilever":  # both solvers within ~1e-13 of the reference: compare them directly
            assert err_lu <= 1e-12 and rel(x_tree, x_lu) <= 1e-12
    assert lin.fallbacks == 0  # every solve above came from the tree elimination


@pytest.mark.parametrize("name", ["tree", "seta"])
def test_one_factorization_serves_many_right_hand_sides(name):
    """``factor_copies`` eliminates the tangent once, at its first right-hand side; every later one
    costs a substitution, bit for bit the solution of a fresh elimination of K, and a solve after
    another matrix was factored in between eliminates K again."""
    scene, state = case(name)
    lin = LinearSolver(scene)
    K = stiffness(scene, state, True)
    m = scene.model
    rng = np.random.default_rng(2)
    rhs = [rng.normal(size=len(lin.free)) for _ in range(3)]
    solve = lin.factor_copies(K)
    before = lin.tree.factorizations
    first = [solve(b)[0] for b in rhs[:2]]
    assert lin.tree.factorizations == before + 1
    other = stiffness(scene, strained(scene, rng, 1.0, 0.01), True)
    lin.solve(other, rhs[0])  # another matrix factored in between: the next solve eliminates K again
    first.append(solve(rhs[2])[0])
    assert lin.tree.factorizations == before + 3
    blocks = wp.array(np.ascontiguousarray(K.data).reshape(-1, 3), dtype=m.types.vec3)
    for b, x in zip(rhs, first):
        full = np.zeros(m.n_dofs)
        full[lin.free] = b
        assert np.array_equal(lin.tree.solve(blocks, full).x[lin.free], x)


def test_structure_cantilever_tree_seta():
    """One chain for a cantilever (one launch per sweep), one chain level per branching level."""
    lin = LinearSolver(cantilever(50, length=500.0).scene)
    assert lin.tree.level_sizes == [1] and lin.tree.n_supernodes == 50
    b = LinearSolver(branched_scene(levels=2, fan=3)[0])
    assert b.tree.level_sizes == [1, 3, 9]
    assert LinearSolver(case("seta")[0]).tree.level_sizes == [1, 4, 16, 64, 256]


def shifted_blocks(scene, K, sigma):
    """The blocks of K - sigma I (the identity on every group's diagonal block)."""
    pat = tangent_pattern(scene)
    data = K.data.copy()
    diag = pat.slots_of(np.arange(pat.n_groups), np.arange(pat.n_groups))
    data[diag[diag >= 0]] -= sigma * np.eye(3)
    return data


@pytest.mark.parametrize("case", ["cantilever", "tree"])
def test_determinant_sign_and_indefinite_tangents(case):
    """det K_ff's sign per copy equals numpy's, also for K - sigma I shifted between eigenvalues
    (indefinite: the pivoting within the blocks is exercised), and the solve stays exact there."""
    scene = cantilever(10, length=300.0).scene if case == "cantilever" else branched_scene(levels=1, fan=3)[0]
    lin = LinearSolver(scene)
    K = stiffness(scene, scene.state())
    A = free_block(scene, K, lin.free).toarray()
    ev = np.sort(np.linalg.eigvals(A).real)
    gaps = [k for k in range(1, len(ev)) if ev[k] - ev[k - 1] > 1e-3 * (abs(ev[k]) + abs(ev[k - 1]))]
    rng = np.random.default_rng(0)
    m = scene.model
    signs = []
    ks = [0, gaps[0], gaps[len(gaps) // 2], gaps[len(gaps) // 2 + 1], gaps[-1]]
    for k in ks:
        sigma = 0.0 if k == 0 else 0.5 * (ev[k - 1] + ev[k])  # k eigenvalues below sigma
        Ks = sp.bsr_matrix((shifted_blocks(scene, K, sigma), K.indices, K.indptr), shape=K.shape)
        b = rng.normal(size=len(lin.free))
        full = np.zeros(m.n_dofs)
        full[lin.free] = b
        sol = lin.tree.solve(wp.array(Ks.data.reshape(-1, 3), dtype=m.types.vec3), full)
        As = A - sigma * np.eye(len(A))
        assert sol.ok.all() and sol.det_sign[0] == np.linalg.slogdet(As)[0] == (-1) ** k
        x = sol.x[lin.free]
        assert np.abs(As @ x - b).max() <= 1e-12 * (np.abs(As).sum(axis=1).max() * np.abs(x).max())
        assert np.abs(lin.solve(Ks, b) - x).max() <= 1e-9 * np.abs(x).max()
        signs.append(int(sol.det_sign[0]))
    assert -1 in signs and 1 in signs[1:]  # both signs met among the indefinite shifts
    assert lin.fallbacks == 0


def test_singular_tangent_is_reported_not_solved():
    """A tangent with a free group decoupled and without stiffness is singular: the tree solve
    flags it (a zero pivot), and Newton's solve returns None (SuperLU agrees it is singular)."""
    scene = cantilever(8, length=300.0).scene
    lin = LinearSolver(scene)
    m = scene.model
    K = stiffness(scene, scene.state())
    pat = tangent_pattern(scene)
    g = 4  # node 4's row and column of blocks removed
    data = K.data.copy()
    data[(pat.block_rows == g) | (pat.block_cols == g)] = 0.0
    Ks = sp.bsr_matrix((data, K.indices, K.indptr), shape=K.shape)
    full = np.zeros(m.n_dofs)
    full[lin.free] = 1.0
    sol = lin.tree.solve(wp.array(data.reshape(-1, 3), dtype=m.types.vec3), full)
    assert not sol.ok.any()
    assert lin.solve(Ks, full[lin.free]) is None  # SuperLU of the copy's block: exactly singular
    assert lin.fallbacks == 1


def ring_scene():
    """A closed square ring of rods (a loop), clamped at one corner, loaded at the opposite one."""
    net = RodNetwork()
    mat, sec = Material(2.0, 0.2), Section.circle(20.0)
    corners = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0], [0, 100, 0], [0, 0, 0]], dtype=float)
    pts = np.concatenate([np.linspace(corners[i], corners[i + 1], 4)[:-1] for i in range(4)])
    edges = net.add_polyline(pts, sec, mat, d1=(0.0, 0.0, 1.0))
    closing = net.add_edge(len(pts) - 1, 0, sec, mat, d1=(0.0, 0.0, 1.0))
    net.add_hinge(edges[-1], closing)
    net.add_hinge(closing, edges[0])
    bf = net.add_boundary_frame(edges[0])
    m = Model(net, device="cpu")
    return Scene(m, [Elasticity(m), PointLoad(m, [6], (0.0, 0.0, -1.0))], [Clamp(m, nodes=[0], frames=[bf])],
                 force_scale=1.0, length_scale=100.0)


def test_loops_fall_back_to_sparse_lu():
    scene = ring_scene()
    with pytest.raises(NotATree):
        TreeSolver(scene)
    lin = LinearSolver(scene)
    assert lin.method == "sparse LU" and lin.tree is None
    K = stiffness(scene, scene.state())
    b = np.random.default_rng(1).normal(size=len(lin.free))
    assert np.array_equal(lin.solve(K, b), spla.splu(free_block(scene, K, lin.free).tocsc()).solve(b))
    r = Newton(scene).solve(scene.state(), scene.model.control())
    assert r.converged and r.iterations > 0


def test_batch_of_copies_in_one_launch_per_level():
    """Copies with different loads share the launches (the level sizes count the copies' chains)
    and each copy's solution equals its own single-copy solve."""
    single = LinearSolver(branched_scene(levels=1, fan=3)[0])
    net, top, bf, leaves, _ = branched_network(levels=1, fan=3)
    B = 3
    m = Model(net, copies=B, device="cpu")
    per_copy = [[(1.0 + c, 0.5 * c, 2.0)] * len(leaves) for c in range(B)]  # each copy its own load
    loads = [PointLoad(m, leaves, per_copy)]  # copy-local leaves
    sc = Scene(m, [Elasticity(m), *loads], [Clamp(m, nodes=[top], frames=[bf])],
               force_scale=3.0, length_scale=400.0)
    lin = LinearSolver(sc)
    assert lin.tree.level_sizes == [B * s for s in single.tree.level_sizes]
    r = Newton(sc).solve(sc.state(), m.control())
    assert r.converged
    K = stiffness(sc, r.state)
    b = np.random.default_rng(2).normal(size=len(lin.free))
    x = lin.solve(K, b)
    x_lu = spla.spsolve(free_block(sc, K, lin.free).tocsc(), b)
    assert rel(x, x_lu) <= 1e-10 and lin.fallbacks == 0


@pytest.mark.parametrize("name", ["cantilever", "tree", "seta"])
def test_tree_placement_equals_the_serial_rebuild(name):
    """Newton's position update on a tree (``Placement``, one Warp launch per chain level)
    equals the serial rebuild parent by parent in numpy, bit for bit, and has one chain level
    per branching level; a network with a loop has none."""
    from warpgecko.solvers.placement import Placement

    scene = {"cantilever": lambda: cantilever(30, length=300.0).scene,
             "tree": lambda: branched_scene(levels=2, fan=3)[0], "seta": lambda: case("seta")[0]}[name]()
    tp = Placement(scene)
    m, h = scene.model, scene.model.host
    rng = np.random.default_rng(3)
    x0, d = rng.normal(size=(m.n_nodes, 3)), rng.normal(size=(m.n_edges, 3))
    want = x0.copy()
    order, parent = [], {}
    known = set(np.flatnonzero(scene.node_free == 0).tolist())
    while len(known) < m.n_nodes:  # breadth first: every edge that joins a known node to a new one
        for e, (i, j) in enumerate(zip(h["edge_i"], h["edge_j"])):
            for a, b, s in ((i, j, 1.0), (j, i, -1.0)):
                if a in known and b not in known and b not in parent:
                    parent[b] = (a, e, s)
                    order.append(b)
        known |= set(parent)
    for n in order:
        a, e, s = parent[n]
        want[n] = want[a] + s * d[e]
    assert np.array_equal(tp.rebuild(x0, d), want)
    assert len(tp.level_sizes) == {"cantilever": 1, "tree": 3, "seta": 5}[name]
    assert Placement(ring_scene()).tree is None


def test_a_subset_of_copies_is_eliminated_alone():
    """``factor_copies(K, copies)``: the tree elimination runs the chains of those copies only (the
    others' supernodes are not touched, their blocks may be garbage) and gives them the solution of
    an elimination of every copy, bit for bit; the others get 0, not ok, inertia -1."""
    net, top, bf, leaves, _ = branched_network(levels=2, fan=3)
    model = Model([net] * 3, device="cpu")
    scene = Scene(model, [Elasticity(model), PointLoad(model, leaves, (5.0, 0.0, 2.0))],
                  [Clamp(model, nodes=[top], frames=[bf])], force_scale=5.0, length_scale=400.0)
    rng = np.random.default_rng(4)
    state = strained(scene, rng, 1.0, 0.01)
    lin = LinearSolver(scene)
    assert lin.tree.level_sizes == [3, 9, 27]
    K = stiffness(scene, state, True)
    b = rng.normal(size=len(lin.free))
    x_all, ok_all = lin.factor_copies(K)(b)
    want = np.array([True, False, True])
    held = ~want[lin.tree.copy_of]  # per supernode
    garbage = K.copy()
    row_group = np.repeat(np.arange(len(K.indptr) - 1), np.diff(K.indptr))  # each block's row
    garbage.data[group_copy(model)[row_group] == 1] = np.nan  # the held copy's blocks
    lin.tree._ok.fill_(7)
    x, ok = lin.factor_copies(garbage, want)(b)
    assert np.all(lin.tree._ok.numpy()[: lin.tree.n_supernodes][held] == 7)  # its chains did not run
    mine = want[lin.free_copy]
    assert ok_all.all() and np.array_equal(ok, want)
    np.testing.assert_array_equal(x[mine], x_all[mine])
    assert not x[~mine].any()
    assert lin.tree.inertia[1] == -1 and lin.fallbacks == 0

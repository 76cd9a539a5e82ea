"""Linear solves with a scene's tangent: K_ff dq_f = rhs on the free DOFs (clamped DOFs removed).

``TreeSolver``: exact block elimination in O(n) for networks whose rods form trees (every
spatula and seta; ``kernels.tree_solve``): an edge's frame and the node it leads to, away from
the clamp, make one 6-DOF supernode, and on a tree of rods the supernodes' coupling graph is a
forest, which elimination from the leaves to the clamp keeps free of fill-in. Each pivot is
checked; a singular block is reported, never used.

``LinearSolver``: what Newton calls. The tree elimination where the network allows it, with the
solution accepted only if every pivot passed and its componentwise backward error
max_i |K_ff dq - rhs|_i / (|K_ff| |dq| + |rhs|)_i (Oettli-Prager: independent of the DOFs'
units) is at most ``BACKWARD_ERROR``; otherwise (loops in the network, a rejected pivot, or a
matrix not in the scene's tangent layout) scipy's sparse LU (SuperLU, partial pivoting), the
reference. A singular tangent gives None.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph
import scipy.sparse.linalg as spla
import warp as wp

from ..device import write_from_host
from ..kernels.tree_solve import tree_solve
from ..per_copy import PerCopy
from .tangent import free_dofs, group_copy, tangent_pattern

#: accepted componentwise backward error of a tree solve (measured on the tests' tangents: tree
#: ~1e-15, SuperLU 1e-14 to 6e-12)
BACKWARD_ERROR = 1e-10
#: a pivot is singular if not above this many machine epsilons of its column in K_ee
PIVOT_EPS = 1e3
#: sets of copies whose recorded sweeps a tree solver keeps (all are dropped when it is full)
MAX_SWEEPS = 32


@dataclass
class TreeSolution:
    """x: the solution over all DOFs (n_dofs; 0 on clamped ones); per copy: ok, every pivot
    passed; det_sign, the sign of det K_ff (the copy's block of the free DOFs); backward_error,
    max_i |K_ff x - b|_i / (|K_ff| |x| + |b|)_i."""

    x: np.ndarray
    ok: np.ndarray
    det_sign: np.ndarray
    backward_error: np.ndarray


@dataclass
class _Sweeps:
    """A set of copies' recorded launches (``TreeSolver._commands``): the matrix they are set to,
    factor's per level (leaves first), forward's (leaves first), back's (root first), the backward
    error's (none where the set has no DOF group), and the device arrays they read (kept alive)."""

    blocks: wp.array
    factor: list
    forward: list
    back: list
    error: list
    arrays: tuple


class NotATree(ValueError):
    """The scene's coupling graph has a loop: block elimination would fill in."""


class TreeSolver:
    """Block elimination for ``scene``'s tangents in the layout of ``solvers.tangent``; raises
    ``NotATree`` if the network's edges or the stencils' couplings close a loop."""

    def __init__(self, scene):
        self.scene, m = scene, scene.model
        self.pattern = pat = tangent_pattern(scene)
        groups = _supernodes(m, scene.node_free, scene.frame_free)
        S = len(groups)
        sn_of = np.full(pat.n_groups, -1, dtype=np.int64)
        for a in range(2):
            g = groups[:, a]
            sn_of[g[g >= 0]] = np.flatnonzero(g >= 0)
        parent, order = _forest(sn_of, pat.block_rows, pat.block_cols, S)
        children, chains, levels = tree_chains(order, parent)
        self.n_supernodes, self.n_chains = S, len(chains)
        self.level_sizes = [len(lv) for lv in levels]
        level_chains = np.array([c for lv in levels for c in lv], dtype=np.int32)
        members = np.array([e for ch in chains for e in ch], dtype=np.int32)
        chain_start = np.concatenate([[0], np.cumsum([len(ch) for ch in chains])]).astype(np.int32)
        child = np.array([c for cs in children for c in cs], dtype=np.int32)
        child_start = np.concatenate([[0], np.cumsum([len(cs) for cs in children])]).astype(np.int32)
        pg = np.where(parent[:, None] >= 0, groups[np.maximum(parent, 0)], -1)
        ab = [(a, b) for a in range(2) for b in range(2)]
        diag = np.stack([pat.slots_of(groups[:, a], groups[:, b]) for a, b in ab], axis=1)
        up = np.stack([pat.slots_of(groups[:, a], pg[:, b]) for a, b in ab], axis=1)
        down = np.stack([pat.slots_of(pg[:, a], groups[:, b]) for a, b in ab], axis=1)
        self.copy_of = group_copy(m)[groups[:, 0]]  # per supernode
        self._levels = levels
        self._chain_copy = self.copy_of[members[chain_start[:-1]]] if len(chains) else np.zeros(0, dtype=np.int64)
        self._group_copy = group_copy(m)
        self._node_start = np.array([sl.start for sl in m.copy_slices("node")])
        self._frame_start = np.array([sl.start for sl in m.copy_slices("frame")])
        dev, t = m.device, m.types
        self._k = kern = tree_solve(m.dtype)
        f = kern.Forest()

        def i32(a):
            return wp.array(np.ascontiguousarray(a, dtype=np.int32), dtype=wp.int32, device=dev)

        f.groups, f.parent, f.child_start, f.child = i32(groups), i32(parent), i32(child_start), i32(child)
        f.diag, f.up, f.down = i32(diag), i32(up), i32(down)
        f.chain_start, f.members, f.level_chains = i32(chain_start), i32(members), i32(level_chains)
        self.forest = f
        n = max(S, 1)
        self._G, self._U = wp.zeros(n, dtype=kern.mat66, device=dev), wp.zeros(n, dtype=kern.mat66, device=dev)
        self._Df, self._Lf = wp.zeros(n, dtype=kern.mat66, device=dev), wp.zeros(n, dtype=kern.mat66, device=dev)
        self._piv = wp.zeros(n, dtype=kern.vec6i, device=dev)
        self._y, self._u, self._xs = (wp.zeros(n, dtype=kern.vec6, device=dev) for _ in range(3))
        self._ok, self._sign = wp.zeros(n, dtype=wp.int32, device=dev), wp.zeros(n, dtype=wp.int32, device=dev)
        self._negative = wp.zeros(n, dtype=wp.int32, device=dev)
        self._rhs = wp.zeros(pat.n_groups, dtype=t.vec3, device=dev)
        self._x = wp.zeros(pat.n_groups, dtype=t.vec3, device=dev)
        self._indptr, self._indices = i32(pat.indptr), i32(pat.indices)
        self._group_free = i32(np.concatenate([scene.node_free, scene.frame_free]))
        self._error = wp.zeros(pat.n_groups, dtype=m.dtype, device=dev)
        self.tiny = m.dtype(PIVOT_EPS * float(np.finfo(t.np).eps))
        self._factored = None  # (the blocks factored, per copy ok, det sign, the copies factored)
        self.factorizations = 0  # matrices eliminated (each then serves any number of right-hand sides)
        self._sweeps = {}  # copies (mask bytes, b"" for all) -> their launches (``_commands``)
        # per copy, the last factored matrix's negative eigenvalues (of its symmetric part, where
        # that matrix is symmetric: the pivot blocks' counts summed, Haynsworth's inertia
        # additivity); -1 where a pivot block's count was undetermined or the copy was not factored
        self.inertia = np.zeros(m.n_copies, dtype=np.int64)

    def _commands(self, blocks: wp.array, copies: np.ndarray) -> _Sweeps:
        """The launches of ``factor`` and ``substitute`` for the chains (and the backward error for
        the DOF groups) of ``copies`` (a boolean mask per copy), recorded once per set
        (``wp.launch(record_cmd=True)``: their arguments packed once, not at every replay), their
        matrix set to ``blocks``. A copy's chains touch no other copy's supernodes, so its solution
        does not depend on which other copies are solved."""
        kern, dev = self._k, self.scene.model.device
        key = b"" if copies.all() else np.packbits(copies).tobytes()
        cmds = self._sweeps.get(key)
        if cmds is None:
            if len(self._sweeps) >= MAX_SWEEPS:
                self._sweeps.clear()
            levels = [[c for c in lv if copies[self._chain_copy[c]]] for lv in self._levels]
            f = self.forest
            if key:  # the same forest, with the chains of these copies only
                f = kern.Forest()
                for name in ("groups", "parent", "child_start", "child", "diag", "up", "down", "chain_start",
                             "members"):
                    setattr(f, name, getattr(self.forest, name))
                f.level_chains = wp.array(np.array([c for lv in levels for c in lv], dtype=np.int32),
                                          dtype=wp.int32, device=dev)
            size = [len(lv) for lv in levels]
            first = np.concatenate([[0], np.cumsum(size)[:-1]]).astype(int)
            rows = wp.array(np.flatnonzero(copies[self._group_copy]).astype(np.int32), dtype=wp.int32, device=dev)

            def rec(kernel, dim, inputs, outputs):
                return wp.launch(kernel, dim=dim, device=dev, inputs=inputs, outputs=outputs, record_cmd=True)
            live = [lv for lv in range(len(levels)) if size[lv]]
            factor = [rec(kern.factor, size[lv], [f, blocks, int(first[lv]), self.tiny],
                          [self._G, self._U, self._Df, self._Lf, self._piv, self._ok, self._sign, self._negative])
                      for lv in reversed(live)]
            forward = [rec(kern.forward, size[lv], [f, blocks, self._rhs, int(first[lv]), self._Df, self._Lf, self._piv],
                           [self._y, self._u]) for lv in reversed(live)]
            back = [rec(kern.back, size[lv], [f, int(first[lv]), self._G, self._y], [self._xs, self._x]) for lv in live]
            error = [rec(kern.backward_error, rows.shape[0], [rows, self._indptr, self._indices, blocks, self._x,
                                                               self._rhs, self._group_free], [self._error])] \
                if rows.shape[0] else []
            cmds = self._sweeps[key] = _Sweeps(blocks, factor, forward, back, error, (f, rows))
        elif cmds.blocks is not blocks:
            for cmd in cmds.factor + cmds.forward + cmds.error:
                cmd.set_param_by_name("blocks", blocks)
            cmds.blocks = blocks
        return cmds

    def factor(self, blocks: wp.array, copies=None) -> None:
        """Eliminate ``blocks`` (as ``TangentPattern.assemble`` returns them) for ``copies`` (a
        boolean mask; default every copy: a copy left out is reported not ok, with inertia -1);
        then ``substitute`` solves with them (until the next ``factor``)."""
        m = self.scene.model
        B, S = m.n_copies, self.n_supernodes
        want = np.ones(B, dtype=bool) if copies is None else np.asarray(copies, dtype=bool)
        for cmd in self._commands(blocks, want).factor:
            cmd.launch()
        ok = want & (np.bincount(self.copy_of, weights=self._ok.numpy()[:S] == 0, minlength=B) == 0)
        sign = 1 - 2 * (np.bincount(self.copy_of, weights=self._sign.numpy()[:S] < 0, minlength=B) % 2)
        neg = self._negative.numpy()[:S]
        undetermined = ~want | (np.bincount(self.copy_of, weights=neg < 0, minlength=B) > 0)
        self.inertia = np.where(undetermined, -1, np.bincount(self.copy_of, weights=np.maximum(neg, 0),
                                                             minlength=B)).astype(np.int64)
        self._factored = (blocks, ok, sign.astype(np.int64), want)
        self.factorizations += 1

    def factored(self, blocks: wp.array, copies=None) -> bool:
        """Whether the last ``factor`` was of ``blocks``, for the same ``copies`` (default all)."""
        if self._factored is None or self._factored[0] is not blocks:
            return False
        want = self._factored[3]
        return bool(want.all()) if copies is None else np.array_equal(want, np.asarray(copies, dtype=bool))

    def substitute(self, rhs: np.ndarray) -> TreeSolution:
        """Solve K_ff x_f = rhs_f for every copy with the last ``factor``'s matrix, ``rhs`` over all
        DOFs (n_dofs; its clamped entries are ignored)."""
        if self._factored is None:
            raise RuntimeError("TreeSolver.substitute before factor")
        blocks, ok, sign, want = self._factored
        m = self.scene.model
        write_from_host(self._rhs, rhs)
        self._x.zero_()
        cmds = self._commands(blocks, want)
        for cmd in cmds.forward + cmds.back + cmds.error:
            cmd.launch()
        err = self._error.numpy()
        N = m.n_nodes
        error = np.maximum(np.maximum.reduceat(err[:N], self._node_start),
                           np.maximum.reduceat(err[N:], self._frame_start))
        return TreeSolution(self._x.numpy().astype(np.float64).ravel(), ok.copy(), sign.copy(),
                            np.where(want, error, np.inf))

    def solve(self, blocks: wp.array, rhs: np.ndarray) -> TreeSolution:
        """Solve K_ff x_f = rhs_f for every copy: ``factor(blocks)``, then ``substitute(rhs)``."""
        self.factor(blocks)
        return self.substitute(rhs)


class LinearSolver:
    """K_ff dq_f = rhs for the tangents of ``scene`` (see the module docstring). ``method``:
    'tree' or 'sparse LU' (the network has loops). The tangent of a batch is block-diagonal (one
    block per copy) and every copy is solved on its own: the tree elimination is local to each
    copy, and SuperLU (the fallback of a copy whose tree solve is refused, or every copy of a
    network with loops) factors each copy's block alone, so that one copy's solution does not
    depend on the other copies; ``solve_copies`` reports which copies were solved."""

    def __init__(self, scene):
        self.scene = scene
        m = scene.model
        self.free, self.free_copy = free_dofs(scene)  # the free DOFs and the copy of each
        self._copy_free = [np.flatnonzero(self.free_copy == c) for c in range(m.n_copies)]
        self._per_free = PerCopy(self.free_copy, m.n_copies)
        try:
            self.tree = TreeSolver(scene)
        except NotATree:
            self.tree = None
        self.method = "tree" if self.tree is not None else "sparse LU"
        self.fallbacks = 0  # copies' tree solves refused (a pivot or the backward error) and done by SuperLU

    def _in_layout(self, K) -> bool:
        pat = self.tree.pattern
        return (isinstance(K, sp.bsr_matrix) and K.blocksize == (3, 3) and K.shape == pat.shape
                and K.indptr.shape == pat.indptr.shape and K.indices.shape == pat.indices.shape
                and np.array_equal(K.indptr, pat.indptr) and np.array_equal(K.indices, pat.indices))

    def _finite(self, dq) -> np.ndarray:
        """Per copy: every entry of its part of dq is finite."""
        return self._per_free.all_finite(dq)

    def _copy_lu(self, K, copies):
        """SuperLU factorizations of the blocks of ``copies`` (None where singular)."""
        Kf = sp.csr_matrix(K)
        out = {}
        for c in copies:
            idx = self.free[self._copy_free[c]]
            try:
                out[c] = spla.splu(Kf[idx][:, idx].tocsc())
            except RuntimeError:
                out[c] = None
        return out

    @staticmethod
    def _lu_solve(lus, idx_of, rhs, dq, ok):
        for c, lu in lus.items():
            if lu is None:
                ok[c] = False
                continue
            x = lu.solve(rhs[idx_of[c]])
            ok[c] = bool(np.all(np.isfinite(x)))
            dq[idx_of[c]] = x

    def solve_copies(self, K, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dq_f, ok) with K_ff dq_f = rhs (``K``: the full tangent, n_dofs x n_dofs, as
        ``solvers.tangent.stiffness`` returns it; ``rhs`` on the free DOFs); ``ok`` per copy:
        False where its block is singular (its part of dq_f is then not a solution)."""
        return self.factor_copies(K)(rhs)

    def factor_copies(self, K, copies=None):
        """A solver rhs -> (dq_f, ok per copy) of K_ff dq_f = rhs for several right-hand sides with
        one tangent: the tree elimination (O(n); the matrix eliminated once, then a substitution per
        right-hand side) where it applies,
        with SuperLU for the copies whose tree solve is refused; else one SuperLU factorization per
        copy. ``copies`` (a boolean mask; default all): the copies whose solutions are wanted (the
        others' blocks of K may be left out, e.g. zero); the others get dq_f = 0 and ok False: the
        tree elimination skips their chains and no SuperLU runs for them."""
        B = len(self._copy_free)
        want = np.ones(B, dtype=bool) if copies is None else np.asarray(copies, dtype=bool)
        if self.tree is not None and self._in_layout(K):
            lus = {}
            m = self.scene.model
            data = np.ascontiguousarray(K.data, dtype=m.types.np).reshape(-1, 3)
            blocks = wp.array(data, dtype=m.types.vec3, device=m.device, copy=not wp.get_device(m.device).is_cpu)

            def tree(rhs):
                dq, ok = self._tree_solve(blocks, rhs, None if copies is None else want)
                redo = [c for c in np.flatnonzero(~ok & want)]
                if redo:
                    self.fallbacks += len(redo)
                    lus.update(self._copy_lu(K, [c for c in redo if c not in lus]))
                    self._lu_solve({c: lus[c] for c in redo}, self._copy_free, rhs, dq, ok)
                return dq, ok  # the tree solve of ``want`` leaves the others 0 and not ok

            return tree
        lus = self._copy_lu(K, np.flatnonzero(want))

        def solve(rhs):
            dq, ok = np.zeros(len(rhs)), want.copy()
            self._lu_solve(lus, self._copy_free, rhs, dq, ok)
            return dq, ok

        return solve

    def solve(self, K, rhs: np.ndarray) -> np.ndarray | None:
        """dq_f with K_ff dq_f = rhs for every copy (``solve_copies``); None if any block is singular."""
        dq, ok = self.solve_copies(K, rhs)
        return dq if ok.all() else None

    def factor(self, K):
        """A solver of K_ff dq = rhs for several right-hand sides with one tangent (``factor_copies``),
        or None if K_ff is singular; the solver returns None for a non-finite solution."""
        fac = self.factor_copies(K)

        def solve(rhs):
            dq, ok = fac(rhs)
            return dq if ok.all() else None

        return solve

    def _tree_solve(self, blocks, rhs, copies=None):
        """The tree solve with the tangent's ``blocks`` for ``copies`` (a boolean mask, default all;
        the others get 0), eliminated once, at their first right-hand side, again only if another
        matrix was factored in between."""
        full = np.zeros(self.scene.model.n_dofs)
        full[self.free] = rhs
        if not self.tree.factored(blocks, copies):
            self.tree.factor(blocks, copies)
        sol = self.tree.substitute(full)
        x = sol.x[self.free]
        return x, sol.ok & (sol.backward_error <= BACKWARD_ERROR) & self._finite(x)


# ---------------------------------------------------------------------- the forest of supernodes
def _bfs_forest(n: int, a: np.ndarray, b: np.ndarray, rank: np.ndarray, what: str):
    """Breadth-first forest of the undirected graph with n vertices and the distinct edges a-b:
    parent of each vertex (-1 at a root) and the visiting order (parents first); each connected
    component is rooted at its vertex of least ``rank``. Raises NotATree if the graph has a loop
    (a forest has n - components edges)."""
    n_comp, label = csgraph.connected_components(sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)),
                                                 directed=False)
    if len(a) != n - n_comp:
        raise NotATree(f"the {what} close a loop ({len(a)} links between {n} vertices in {n_comp} components)")
    by = np.lexsort((rank, label))
    roots = by[np.flatnonzero(np.r_[True, label[by][1:] != label[by][:-1]])]
    # one search from a virtual vertex n joined to every root
    G = sp.coo_matrix((np.ones(len(a) + len(roots)), (np.r_[a, np.full(len(roots), n)], np.r_[b, roots])),
                      shape=(n + 1, n + 1)).tocsr()
    order, pred = csgraph.breadth_first_order(G, n, directed=False, return_predecessors=True)
    parent = pred[:n].astype(np.int64)
    parent[parent == n] = -1
    return parent, order[1:]


def node_forest(model, node_free):
    """The network's nodes as a breadth-first forest from the clamped nodes (each component rooted
    at a clamped node where it has one, else at its first node): (parent node of each node, -1 at a
    root; the order, parents first; the edge joining each node to its parent, -1 at a root).
    Raises NotATree if the edges close a loop or two edges join the same two nodes."""
    h, N = model.host, model.n_nodes
    ei, ej = h["edge_i"].astype(np.int64), h["edge_j"].astype(np.int64)
    key = np.minimum(ei, ej) * N + np.maximum(ei, ej)
    by_key = np.argsort(key)
    if np.any(np.diff(key[by_key]) == 0):
        raise NotATree("two edges join the same two nodes")
    rank = np.where(node_free == 0, 0, N) + np.arange(N)  # the clamped nodes first
    parent, order = _bfs_forest(N, ei, ej, rank, "edges")
    child = order[parent[order] >= 0]
    p = parent[child]
    edge = np.full(N, -1, dtype=np.int64)
    edge[child] = by_key[np.searchsorted(key[by_key], np.minimum(p, child) * N + np.maximum(p, child))]
    return parent, order, edge


def _supernodes(model, node_free, frame_free) -> np.ndarray:
    """(S, 2) DOF groups of each supernode (node n -> group n, frame k -> N + k; -1: none),
    clamped groups removed. Breadth first from the clamped nodes through the edges: each edge's
    frame joins the node the edge leads to. Raises NotATree if the edges close a loop."""
    N = model.n_nodes
    ef = model.host["edge_frame"].astype(np.int64)
    parent, order, parent_edge = node_forest(model, node_free)
    child = order[parent[order] >= 0]
    edge = parent_edge[child]
    frame_of = np.full(N, -1, dtype=np.int64)
    frame_of[child] = N + ef[edge]  # each edge's frame joins the node it leads to
    paired = np.zeros(model.n_frames, dtype=bool)
    paired[ef[edge]] = True
    g = np.concatenate([np.column_stack([order, frame_of[order]]),
                        np.column_stack([N + np.flatnonzero(~paired), np.full(int((~paired).sum()), -1)])])
    free = np.concatenate([node_free, frame_free]).astype(bool)
    g = np.where((g >= 0) & free[np.maximum(g, 0)], g, -1)
    g[:, 0], g[:, 1] = np.where(g[:, 0] >= 0, g[:, 0], g[:, 1]), np.where(g[:, 0] >= 0, g[:, 1], -1)
    return g[g[:, 0] >= 0]


def _forest(sn_of, rows, cols, S):
    """Parent of each supernode and a breadth-first order (parents first; each component rooted at
    its first supernode), from the coupled block pairs (rows, cols) (groups); raises NotATree on a
    loop."""
    a, b = sn_of[rows], sn_of[cols]
    keep = (a >= 0) & (b >= 0) & (a != b)
    links = np.unique(np.minimum(a[keep], b[keep]) * S + np.maximum(a[keep], b[keep]))
    return _bfs_forest(S, links // S, links % S, np.arange(S), "stencils' couplings")


def tree_chains(order, parent):
    """(children of each vertex, chains, levels) of a forest given by ``parent`` (-1 at a root) and
    ``order`` (parents before children): chains are member lists, leaf end first; levels, chain
    indices per level, root level 0. A chain starts at a root or at a child of a vertex with several
    children and runs down while its vertices have exactly one child."""
    children = [[] for _ in range(len(parent))]
    for e in order:
        if parent[e] >= 0:
            children[parent[e]].append(e)
    chains, levels, chain_level, chain_of = [], [], [], {}
    for h in order:
        p = parent[h]
        if p >= 0 and len(children[p]) == 1:
            continue  # h continues its parent's chain
        path = [h]
        while len(children[path[-1]]) == 1:
            path.append(children[path[-1]][0])
        level = 0 if p < 0 else chain_level[chain_of[p]] + 1
        c = len(chains)
        chains.append(path[::-1])
        chain_level.append(level)
        for e in path:
            chain_of[e] = c
        while len(levels) <= level:
            levels.append([])
        levels[level].append(c)
    return children, chains, levels

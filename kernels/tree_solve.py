"""Exact block elimination of a tangent whose block graph is a forest (``solvers.linear``).

The DOF groups (3 DOFs: a node's translations or a frame's spins) are gathered into *supernodes*
of at most two groups (an edge's frame with the node it leads to), so that the coupling graph of
the supernodes of a tree-shaped rod network is a forest. Every supernode e has a 6x6 diagonal
block K_ee (an absent or clamped group: identity there, zero couplings, zero right-hand side) and,
except a root, blocks K_ep, K_pe with its parent p. Elimination from the leaves to the roots
(block Gaussian elimination in that order creates no fill-in on a forest):

    D_e = K_ee - sum_children c U_c,        b'_e = b_e - sum_c u_c,
    y_e = D_e^-1 b'_e,   G_e = D_e^-1 K_ep,  U_e = K_pe G_e,   u_e = K_pe y_e,

then from the roots to the leaves x_e = y_e - G_e x_p. det K = prod_e det D_e. The matrix is
eliminated once (``factor``: G, U and the factors of every D_e); each right-hand side then costs a
sweep up (``forward``: b', y, u) and one down (``back``).

The forest is cut into *chains* (a path whose inner supernodes have one child each), and chains
into levels (a chain's parent chain sits one level up). One thread runs one chain serially; one
launch runs all chains of a level over all copies of a batch (a cantilever: one launch per sweep;
a seta: one per branching level).

Each D_e is factored by Gaussian elimination with partial pivoting. A pivot whose magnitude is
not above ``tiny`` times the largest magnitude in its column of K_ee (before the children's
updates) flags the supernode as singular (``ok`` = 0): the caller must not use the solution.
``backward_error`` measures the solution against the blocks it solved: per DOF group row,
max_c |K x - b|_c / (|K| |x| + |b|)_c (Oettli-Prager, independent of the DOFs' units).
"""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types


@functools.cache
def tree_solve(dtype) -> SimpleNamespace:
    t = types(dtype)
    vec3 = t.vec3
    vec6 = wp.types.vector(6, dtype)
    mat66 = wp.types.matrix((6, 6), dtype)
    vec6i = wp.types.vector(6, wp.int32)
    kernel = wp.kernel(enable_backward=False, module=module_name(__name__, dtype))

    @wp.struct
    class Forest:
        groups: wp.array2d(dtype=wp.int32)  # [supernode, 2]: its DOF groups, -1 if none (absent or clamped)
        parent: wp.array(dtype=wp.int32)  # -1 for a root
        child_start: wp.array(dtype=wp.int32)  # children of e: child[child_start[e]:child_start[e + 1]]
        child: wp.array(dtype=wp.int32)
        diag: wp.array2d(dtype=wp.int32)  # [e, 2a + b]: slot of block (groups[e, a], groups[e, b]), -1 none
        up: wp.array2d(dtype=wp.int32)  # [e, 2a + b]: slot of (groups[e, a], groups[parent, b])
        down: wp.array2d(dtype=wp.int32)  # [e, 2a + b]: slot of (groups[parent, a], groups[e, b])
        chain_start: wp.array(dtype=wp.int32)  # chain c: members[chain_start[c]:chain_start[c + 1]], leaf end first
        members: wp.array(dtype=wp.int32)
        level_chains: wp.array(dtype=wp.int32)  # the chains, ordered by level

    @wp.func
    def gather(blocks: wp.array(dtype=vec3), slots: wp.array2d(dtype=wp.int32), e: int):
        """The 6x6 block of four 3x3 slots (row i of slot k at blocks[3 k + i]; no slot: zeros)."""
        M = mat66()
        for a in range(2):
            for b in range(2):
                k = slots[e, 2 * a + b]
                if k >= 0:
                    for i in range(3):
                        r = blocks[3 * k + i]
                        for j in range(3):
                            M[3 * a + i, 3 * b + j] = r[j]
        return M

    @wp.func
    def lu(D: mat66, tiny: dtype, scale: vec6):
        """Gaussian elimination of D with partial pivoting: the eliminated D (its upper triangle),
        the multipliers L[i, k] and the row piv[k] swapped with k at step k, for ``substitute``;
        ok = 0 if a pivot is not above tiny * scale[column]; the sign of det D. (Every loop has
        constant bounds, so that Warp unrolls it and all indices are constants.)"""
        ok = int(1)
        sign = int(1)
        L = mat66()
        piv = vec6i()
        for k in range(6):
            p = k
            best = wp.abs(D[k, k])
            for i in range(6):
                if i > k:
                    v = wp.abs(D[i, k])
                    if v > best:
                        best = v
                        p = i
            if best > tiny * scale[k]:
                pass
            else:
                ok = 0
            piv[k] = p
            if p != k:
                sign = -sign
                for i in range(6):
                    if i == p:
                        for j in range(6):
                            tmp = D[k, j]
                            D[k, j] = D[i, j]
                            D[i, j] = tmp
            pv = D[k, k]
            if pv < dtype(0.0):
                sign = -sign
            inv = dtype(1.0) / pv
            for i in range(6):
                if i > k:
                    f = D[i, k] * inv
                    L[i, k] = f
                    for j in range(6):
                        if j > k:
                            D[i, j] = D[i, j] - f * D[k, j]
        return D, L, piv, ok, sign

    @wp.func
    def negative_pivots(D: mat66):
        """The number of negative eigenvalues of the symmetric part of D (Sylvester's law of
        inertia): the negative pivots of its symmetric elimination without interchanges; -1 if a
        pivot is zero (the count undetermined)."""
        S = dtype(0.5) * (D + wp.transpose(D))
        count = int(0)
        zero = int(0)
        for k in range(6):
            pv = S[k, k]
            if pv == dtype(0.0):
                zero = 1
            else:
                if pv < dtype(0.0):
                    count = count + 1
                for i in range(6):
                    if i > k:
                        f = S[i, k] / pv
                        for j in range(6):
                            if j > k:
                                S[i, j] = S[i, j] - f * S[k, j]
        if zero == 1:
            count = -1
        return count

    @wp.func
    def substitute(D: mat66, L: mat66, piv: vec6i, b: vec6):
        """D^-1 b from the factors of ``lu``: the row swaps and eliminations of its steps, then back
        substitution."""
        for k in range(6):
            p = piv[k]
            for i in range(6):
                if i == p:
                    if i != k:
                        tmp = b[k]
                        b[k] = b[i]
                        b[i] = tmp
            for i in range(6):
                if i > k:
                    b[i] = b[i] - L[i, k] * b[k]
        for kk in range(6):
            k = 5 - kk
            inv = dtype(1.0) / D[k, k]
            acc = b[k]
            for i in range(6):
                if i > k:
                    acc = acc - D[k, i] * b[i]
            b[k] = acc * inv
        return b

    @kernel
    def factor(f: Forest, blocks: wp.array(dtype=vec3), first: int, tiny: dtype, G: wp.array(dtype=mat66),
               U: wp.array(dtype=mat66), Df: wp.array(dtype=mat66), Lf: wp.array(dtype=mat66),
               piv: wp.array(dtype=vec6i), ok: wp.array(dtype=wp.int32), sign: wp.array(dtype=wp.int32),
               negative: wp.array(dtype=wp.int32)):
        """Eliminate the chains level_chains[first + tid], leaf end first (the matrix alone); per
        supernode the sign of its pivot block's determinant and its count of negative eigenvalues
        (``negative_pivots``: summed over a symmetric matrix's supernodes, its inertia)."""
        c = f.level_chains[first + wp.tid()]
        for m in range(f.chain_start[c], f.chain_start[c + 1]):
            e = f.members[m]
            D = gather(blocks, f.diag, e)
            for a in range(2):
                if f.groups[e, a] < 0:
                    for i in range(3):
                        D[3 * a + i, 3 * a + i] = dtype(1.0)
            scale = vec6()
            for j in range(6):
                for i in range(6):
                    scale[j] = wp.max(scale[j], wp.abs(D[i, j]))
            for k in range(f.child_start[e], f.child_start[e + 1]):
                D = D - U[f.child[k]]
            negative[e] = negative_pivots(D)
            De, Le, pe, good, sg = lu(D, tiny, scale)
            p = f.parent[e]
            Ge = mat66()
            if p >= 0:
                Kep = gather(blocks, f.up, e)
                for j in range(6):
                    col = substitute(De, Le, pe, vec6(Kep[0, j], Kep[1, j], Kep[2, j], Kep[3, j], Kep[4, j], Kep[5, j]))
                    for i in range(6):
                        Ge[i, j] = col[i]
            G[e] = Ge
            Df[e] = De
            Lf[e] = Le
            piv[e] = pe
            ok[e] = good
            sign[e] = sg
            if p >= 0:
                U[e] = gather(blocks, f.down, e) @ Ge

    @kernel
    def forward(f: Forest, blocks: wp.array(dtype=vec3), rhs: wp.array(dtype=vec3), first: int,
                Df: wp.array(dtype=mat66), Lf: wp.array(dtype=mat66), piv: wp.array(dtype=vec6i),
                y: wp.array(dtype=vec6), u: wp.array(dtype=vec6)):
        """The right-hand side's elimination along the chains level_chains[first + tid], leaf end
        first, with the factors of ``factor``."""
        c = f.level_chains[first + wp.tid()]
        for m in range(f.chain_start[c], f.chain_start[c + 1]):
            e = f.members[m]
            b = vec6()
            for a in range(2):
                g = f.groups[e, a]
                if g >= 0:
                    r = rhs[g]
                    for i in range(3):
                        b[3 * a + i] = r[i]
            for k in range(f.child_start[e], f.child_start[e + 1]):
                b = b - u[f.child[k]]
            ye = substitute(Df[e], Lf[e], piv[e], b)
            y[e] = ye
            if f.parent[e] >= 0:
                u[e] = gather(blocks, f.down, e) @ ye

    @kernel
    def back(f: Forest, first: int, G: wp.array(dtype=mat66), y: wp.array(dtype=vec6), xs: wp.array(dtype=vec6),
             x: wp.array(dtype=vec3)):
        """Substitute along the chains level_chains[first + tid], root end first; x per DOF group."""
        c = f.level_chains[first + wp.tid()]
        lo = f.chain_start[c]
        for mm in range(f.chain_start[c + 1] - lo):
            e = f.members[f.chain_start[c + 1] - 1 - mm]
            v = y[e]
            p = f.parent[e]
            if p >= 0:
                v = v - G[e] @ xs[p]
            xs[e] = v
            for a in range(2):
                g = f.groups[e, a]
                if g >= 0:
                    x[g] = vec3(v[3 * a], v[3 * a + 1], v[3 * a + 2])

    @kernel
    def backward_error(rows: wp.array(dtype=wp.int32), indptr: wp.array(dtype=wp.int32),
                       indices: wp.array(dtype=wp.int32), blocks: wp.array(dtype=vec3), x: wp.array(dtype=vec3),
                       rhs: wp.array(dtype=vec3), free: wp.array(dtype=wp.int32), out: wp.array(dtype=dtype)):
        """Componentwise backward error of block row g = rows[tid] (3x3 blocks in BSR order; 0 if
        not free)."""
        g = rows[wp.tid()]
        worst = dtype(0.0)
        if free[g] != 0:
            r = -rhs[g]
            bound = wp.abs(rhs[g])
            for k in range(indptr[g], indptr[g + 1]):
                xc = x[indices[k]]
                for i in range(3):
                    row = blocks[3 * k + i]
                    r[i] = r[i] + wp.dot(row, xc)
                    bound[i] = bound[i] + wp.dot(wp.abs(row), wp.abs(xc))
            for i in range(3):
                if wp.abs(r[i]) > dtype(0.0):
                    if bound[i] > dtype(0.0):
                        worst = wp.max(worst, wp.abs(r[i]) / bound[i])
                    else:
                        worst = dtype(1.0e300)
        out[g] = worst

    return SimpleNamespace(Forest=Forest, factor=factor, forward=forward, back=back, backward_error=backward_error,
                           vec6=vec6, vec6i=vec6i, mat66=mat66)

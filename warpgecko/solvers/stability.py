"""The stability of an equilibrium, by the inertia of its tangent.

An equilibrium of the scene's energy is stable (a local minimum) where the tangent on the free
DOFs, K_ff — the energy's Hessian there — is positive definite; it is a saddle with as many
directions of descent as K_ff has negative eigenvalues. ``negative_eigenvalues`` counts them
exactly, without computing an eigenvalue, by Sylvester's law of inertia: the symmetric part of
K_ff (at an equilibrium K_ff is symmetric to round-off) factored as P^T L D L^T P with pivots on
the diagonal only (SuperLU in its symmetric mode, no row interchange, a fill-reducing ordering P)
has as many negative eigenvalues as D has negative entries. The count does not depend on the DOFs'
units (nm, rad): a diagonal scaling is a congruence. A copy whose elimination met a zero pivot, or
needed a row interchange, is singular to working precision (a fold, a free rigid motion): -1.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .tangent import free_dofs, stiffness


def negative_eigenvalues(scene, state, control=None) -> np.ndarray:
    """Per copy of ``scene``'s model, the number of negative eigenvalues of the symmetric part of
    its tangent K_ff at ``state`` under ``control`` (the exact Jacobian of every static effect):
    0 at a stable equilibrium, k > 0 at a saddle with k directions of descent, -1 where K_ff is
    singular to working precision (module docstring)."""
    free, copy = free_dofs(scene)
    K = stiffness(scene, state, True, control).tocsr()
    out = np.empty(scene.model.n_copies, dtype=np.int64)
    for c in range(scene.model.n_copies):
        idx = free[copy == c]
        Kc = K[idx][:, idx]
        S = sp.csc_matrix(0.5 * (Kc + Kc.T))
        try:
            lu = spla.splu(S, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           options={"SymmetricMode": True})
        except RuntimeError:  # an exactly zero pivot
            out[c] = -1
            continue
        d = lu.U.diagonal()
        if not np.array_equal(lu.perm_r, lu.perm_c) or not np.all(np.isfinite(d)) or np.any(d == 0.0):
            out[c] = -1
        else:
            out[c] = int(np.count_nonzero(d < 0.0))
    return out

"""Static Newton-Raphson on the scene's residual: the reference solver.

Residual g(q) = generalized forces of all static effects (the same kernels the relaxation runs),
restricted to the free DOFs. Tangent K = -dg/dq assembled from the stencils' exact local Jacobians
(``solvers.tangent``); an effect may supply an approximate tangent instead (the paper's adhesion
law), in which case the measured order of convergence shows it. Step: K dq = g, then
x += a dx and q <- exp(a dtheta) q, with
Crisfield's line search on the work of the residual along the step (``_line_search``). Load stepping with step cutting: ``protocol.follow``.
"""
from __future__ import annotations

import time

import numpy as np
import scipy.sparse.linalg as spla
import warp as wp

from .. import so3
from ..validation import positive
from .result import SolveResult
from .tangent import stiffness


class Newton:
    def __init__(self, scene, tol: float | None = None, max_iter: int = 40, max_halvings: int = 20):
        """``tol``: residual measure to reach (default max(1e-10, 30 x the scene's round-off floor))."""
        if scene.model.dtype is not wp.float64:
            raise ValueError("the Newton reference solver needs a float64 model")
        tol = max(1e-10, 30.0 * scene.roundoff_floor()) if tol is None else float(positive("tol", tol))
        self.scene, self.tol, self.max_iter, self.max_halvings = scene, tol, int(max_iter), int(max_halvings)
        m = scene.model
        node_dofs = np.repeat(scene.node_free.astype(bool), 3)
        frame_dofs = np.repeat(scene.frame_free.astype(bool), 3)
        self.free = np.flatnonzero(np.concatenate([node_dofs, frame_dofs]))

    def _forces(self, state, control):
        f, tau = self.scene.evaluate_forces(state, control)
        g = np.concatenate([f.numpy().astype(np.float64).ravel(), tau.numpy().astype(np.float64).ravel()])
        return g, self.scene.residual(f, tau)

    def _place(self, st, x0, q0, dx, dth, a):
        st.x.assign(x0 + a * dx)
        st.q.assign(so3.quat_mul(so3.quat_from_rotvec(a * dth), q0))

    def _line_search(self, st, control, x0, q0, dx, dth, s0, beta=0.8, max_secant=6):
        """Crisfield's line search on the work of the residual along the step,
        s(a) = dq . g(q + a dq)  (aJ; s(0) = dq . K dq > 0 for a positive tangent): accept the first
        a with |s(a)| <= beta |s(0)|, trying a = 1 first and then regula falsi; non-finite states
        halve a. Returns (a, g, residual) or (None, None, None)."""
        step = np.concatenate([dx.ravel(), dth.ravel()])
        lo, s_lo, a = 0.0, s0, 1.0
        best = None
        for _ in range(self.max_halvings):
            self._place(st, x0, q0, dx, dth, a)
            g, res = self._forces(st, control)
            if not np.all(np.isfinite(g)):
                a *= 0.5
                continue
            s = float(step @ g)
            if best is None or abs(s) < best[0]:
                best = (abs(s), a, g, res)
            if abs(s) <= beta * abs(s0) or max_secant == 0:
                return a, g, res
            max_secant -= 1
            if s * s_lo < 0 or s < 0:  # bracketed (or overshoot): regula falsi between lo and a
                a = lo + (a - lo) * s_lo / (s_lo - s)
            else:  # same sign: the work still decreases; extend or keep lo
                lo, s_lo = a, s
                a = min(2.0 * a, 4.0)
        if best is None:
            return None, None, None
        self._place(st, x0, q0, dx, dth, best[1])
        return best[1], best[2], best[3]

    def solve(self, state, control, max_iter: int | None = None) -> SolveResult:
        """Newton iterations from ``state`` (not modified) to equilibrium under ``control``
        (at most ``max_iter``, default the solver's)."""
        max_iter = self.max_iter if max_iter is None else int(max_iter)
        t0 = time.perf_counter()
        sc, m = self.scene, self.scene.model
        st = state.copy()
        sc.apply_constraints(st, control)
        x0, q0 = st.positions(), st.rotations()
        g, res = self._forces(st, control)
        history = [float(res.max())]
        message, converged, it = "", False, 0
        for it in range(1, max_iter + 1):
            if not np.all(np.isfinite(g)):
                message = "non-finite residual"
                break
            if res.max() <= self.tol:
                converged, it = True, it - 1
                break
            K = stiffness(sc, st)[self.free][:, self.free].tocsc()
            try:
                dq = spla.spsolve(K, g[self.free])
            except RuntimeError as err:  # singular factor
                message = f"singular tangent ({err})"
                break
            if not np.all(np.isfinite(dq)):
                message = "singular tangent (non-finite Newton step)"
                break
            step = np.zeros(m.n_dofs)
            step[self.free] = dq
            dx, dth = step[: 3 * m.n_nodes].reshape(-1, 3), step[3 * m.n_nodes:].reshape(-1, 3)
            a, g_new, res_new = self._line_search(st, control, x0, q0, dx, dth, float(dq @ g[self.free]))
            if a is None:
                message = "line search failed: no finite state along the Newton step"
                st.x.assign(x0)
                st.q.assign(q0)
                g, res = self._forces(st, control)
                break
            x0, q0, g, res = st.positions(), st.rotations(), g_new, res_new
            history.append(float(res.max()))
        else:
            converged = bool(res.max() <= self.tol)
            message = "" if converged else f"no convergence in {max_iter} iterations"
        return SolveResult(converged=converged, iterations=it, residual=res, method="newton", message=message,
                           history=history, wall_s=time.perf_counter() - t0, state=st,
                           rates=convergence_orders(history))


def convergence_orders(history, floor: float = 1e-11) -> list[float]:
    """Measured orders p_k = log(r_k+1/r_k) / log(r_k/r_k-1) over the asymptotic phase
    (r_k < 1e-2, r_k+1 above the round-off ``floor``): 2 for quadratic convergence, 1 for linear."""
    r = np.asarray(history, dtype=float)
    out = []
    for k in range(1, len(r) - 1):
        a, b, c = r[k - 1], r[k], r[k + 1]
        if c > floor and c < b < min(a, 1e-2):
            out.append(float(np.log(c / b) / np.log(b / a)))
    return out

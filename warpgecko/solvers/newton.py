"""Static Newton-Raphson on the scene's residual: the reference solver.

Residual g(q) = generalized forces of all static effects (the same kernels the relaxation runs),
restricted to the free DOFs. Tangent K = -dg/dq assembled from the stencils' exact local Jacobians
(``solvers.tangent``); an effect may supply an approximate tangent instead (the paper's adhesion
law, unless ``tangent='exact'``), in which case the measured order of convergence shows it.
Step: K dq = g, then x += a dx and q <- exp(a dtheta) q, with Crisfield's line search on the work of
the residual along the step (``_line_search``); a change of the clamps' prescribed values enters as
a linear predictor. Load stepping with step cutting: ``protocol.follow``.
"""
from __future__ import annotations

import time

import numpy as np
import warp as wp

from .. import so3
from ..validation import choice, positive
from .linear import LinearSolver
from .result import SolveResult
from .tangent import stiffness


class Newton:
    def __init__(self, scene, tol: float | None = None, max_iter: int = 40, max_halvings: int = 20,
                 tangent: str = "effects"):
        """``tol``: residual measure to reach (default max(1e-10, 30 x the scene's round-off floor));
        ``tangent``: 'effects' (each effect's own, e.g. the paper's approximate adhesion tangent) or
        'exact' (the full Jacobian of the same residual: quadratic convergence for every variant)."""
        self.exact = choice("tangent", tangent, ("effects", "exact")) == "exact"
        if scene.model.dtype is not wp.float64:
            raise ValueError("the Newton reference solver needs a float64 model")
        tol = max(1e-10, 30.0 * scene.roundoff_floor()) if tol is None else float(positive("tol", tol))
        self.scene, self.tol, self.max_iter, self.max_halvings = scene, tol, int(max_iter), int(max_halvings)
        m = scene.model
        self._scale = np.concatenate([np.full(3 * m.n_nodes, 1.0 / scene.force_scale),
                                      np.full(3 * m.n_frames, 1.0 / (scene.force_scale * scene.length_scale))])
        node_dofs = np.repeat(scene.node_free.astype(bool), 3)
        frame_dofs = np.repeat(scene.frame_free.astype(bool), 3)
        self.free = np.flatnonzero(np.concatenate([node_dofs, frame_dofs]))
        self._linear = LinearSolver(scene)

    def _forces(self, state, control):
        f, tau = self.scene.evaluate_forces(state, control)
        g = np.concatenate([f.numpy().astype(np.float64).ravel(), tau.numpy().astype(np.float64).ravel()])
        return g, self.scene.residual(f, tau)

    def _merit(self, g) -> float:
        """Sum of squares of the scaled residual over the free DOFs (the line search's merit)."""
        r = g[self.free] * self._scale[self.free]
        return float(r @ r)

    def _place(self, st, x0, q0, dx, dth, a):
        st.x.assign(x0 + a * dx)
        st.q.assign(so3.quat_mul(so3.quat_from_rotvec(a * dth), q0))

    def _line_search(self, st, control, x0, q0, dx, dth, g0, res0, beta=0.8, max_secant=6):
        """Crisfield's line search on the work of the residual along the step,
        s(a) = dq . g(q + a dq) (aJ): a = 1 is taken if it reduces the merit (``_merit``) or the work
        (|s(1)| <= beta |s(0)|); otherwise regula falsi on s where s(0) > 0, else halving on the
        merit. Non-finite states halve a. Returns (a, g, residual) of the best point, or None."""
        step = np.concatenate([dx.ravel(), dth.ravel()])
        s0 = float(step @ g0)
        r0 = self._merit(g0)
        lo, s_lo, a = 0.0, s0, 1.0
        best = None
        for _ in range(self.max_halvings):
            self._place(st, x0, q0, dx, dth, a)
            g, res = self._forces(st, control)
            if not np.all(np.isfinite(g)):
                a *= 0.5
                continue
            s, r = float(step @ g), self._merit(g)
            if best is None or r < best[0]:
                best = (r, a, g, res)
            if r < r0 or (s0 > 0 and abs(s) <= beta * s0):
                return a, g, res
            if s0 > 0 and max_secant > 0:
                max_secant -= 1
                if s < 0 or s * s_lo < 0:  # bracketed: regula falsi between lo and a
                    a = lo + (a - lo) * s_lo / (s_lo - s)
                else:  # the work still decreases beyond a: move the bracket's lower end
                    lo, s_lo = a, s
                    a = min(2.0 * a, 4.0)
            else:
                a *= 0.5
        if best is None:
            return None
        self._place(st, x0, q0, dx, dth, best[1])
        return best[1], best[2], best[3]

    def _step(self, K, rhs):
        """Solve K dq = rhs on the free DOFs (``solvers.linear``: O(n) tree elimination, or SuperLU);
        None if the tangent is singular."""
        return self._linear.solve(K, rhs)

    def _split(self, full):
        m = self.scene.model
        return full[: 3 * m.n_nodes].reshape(-1, 3), full[3 * m.n_nodes:].reshape(-1, 3)

    def solve(self, state, control, max_iter: int | None = None) -> SolveResult:
        """Newton iterations from ``state`` (not modified) to equilibrium under ``control``
        (at most ``max_iter``, default the solver's). A change of the prescribed (clamped) DOFs is
        also tried as a linear predictor, K_ff dq_f = g_f - K_fc dq_c, from ``state`` itself; the
        start with the smaller residual (predictor, or the clamped DOFs moved alone) is taken."""
        max_iter = self.max_iter if max_iter is None else int(max_iter)
        t0 = time.perf_counter()
        sc, m = self.scene, self.scene.model
        st = state.copy()
        x_old, q_old = st.positions(), st.rotations()
        sc.apply_constraints(st, control)
        x_new, q_new = st.positions(), st.rotations()
        dc = np.concatenate([(x_new - x_old).ravel(),
                             so3.rotvec_from_quat(so3.quat_mul(q_new, so3.quat_conj(q_old))).ravel()])
        message, converged, it = "", False, 0
        if np.abs(dc).max() > 0.0:
            _, res_plain = self._forces(st, control)  # the clamped DOFs moved alone
            st.x.assign(x_old)
            st.q.assign(q_old)
            g, _ = self._forces(st, control)
            K = stiffness(sc, st, self.exact)
            fixed = np.setdiff1d(np.arange(m.n_dofs), self.free)
            dq = self._step(K, g[self.free] - K.tocsr()[self.free][:, fixed] @ dc[fixed])
            full = dc.copy()
            if dq is not None:
                full[self.free] = dq
            dx, dth = self._split(full)
            self._place(st, x_old, q_old, dx, dth, 1.0)
            g, res = self._forces(st, control)
            if not (np.all(np.isfinite(g)) and res.max() < res_plain.max()):  # keep the better start
                st.x.assign(x_new)
                st.q.assign(q_new)
        x0, q0 = st.positions(), st.rotations()
        g, res = self._forces(st, control)
        history = [float(res.max())]
        for it in range(1, max_iter + 1):
            if not np.all(np.isfinite(g)):
                message = "non-finite residual"
                break
            if res.max() <= self.tol:
                converged, it = True, it - 1
                break
            dq = self._step(stiffness(sc, st, self.exact), g[self.free])
            if dq is None:
                message = "singular tangent"
                break
            full = np.zeros(m.n_dofs)
            full[self.free] = dq
            dx, dth = self._split(full)
            found = self._line_search(st, control, x0, q0, dx, dth, g, res)
            if found is None:
                message = "line search failed: no finite state along the Newton step"
                st.x.assign(x0)
                st.q.assign(q0)
                g, res = self._forces(st, control)
                break
            _, g, res = found
            x0, q0 = st.positions(), st.rotations()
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

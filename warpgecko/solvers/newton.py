"""Static Newton on the scene's residual: the reference solver.

Residual g(q) = generalized forces of all static effects (the same kernels the relaxation runs),
restricted to the free DOFs. Tangent K = -dg/dq assembled from the stencils' exact local Jacobians
(``solvers.tangent``); an effect may supply an approximate tangent instead (the paper's adhesion
law, unless ``tangent='exact'``), in which case the measured order of convergence shows it.

Correction dq = K^-1 g, update x += a dx, q <- exp(a dtheta) q. The damping a is Deuflhard's
error-oriented (affine-covariant) strategy (NLEQ-ERR; Deuflhard, Newton Methods for Nonlinear
Problems, 2004, sec. 3.3): with the simplified correction dq' = K(q)^-1 g(q + a dq) (the same
factorization), a step is accepted when the contraction theta = |dq'|/|dq| < 1 - a/4, else a is
reduced to min(a/2, mu') (but by at most a factor 10 at a time: far from the solution the
estimate is unreliable) with the Kantorovich estimate mu' = a^2 |dq| / (2 |dq' - (1 - a) dq|);
the next step starts from the prediction mu = |dq_prev| |dq'_prev| / (|dq'_prev - dq| |dq|) a_prev.
Norms are root-mean-square over the free DOFs of positions / L_s and rotations x frame length / L_s:
the test does not depend on how stiff each DOF is, and it needs no energy (the paper's adhesion and
dead moments have none). No step rotates a frame by more than MAX_ROTATION or moves a node by more
than L_s (a trust region for nearly singular tangents).

Position update (``_place``): the linearized step moves nodes along the tangent of a rotation, so a
full step that turns an edge by theta stretches it by theta^2/2 -- in a nearly inextensible rod a
force far above the load, which no line search on the residual, the energy or the simplified
correction accepts (the old residual line search stalled). On a tree held at one clamped node per
component the positions are rebuilt edge by edge from the clamp so that each edge's strain stays on
its linear prediction; other networks update additively.

Stopping rule (``solvers.convergence``): a full step whose simplified correction, or an iterate
whose correction, is at most tol_disp L_s at every DOF (the correction is the first-order error of
the iterate) gives the corrected state; it is returned as converged if it also meets both residual
measures (force <= tol, displacement <= disp_tol). A change of the clamps' prescribed values enters
as a linear predictor. Load stepping with adaptive steps: ``protocol.follow``.
"""
from __future__ import annotations

import time

import numpy as np
import warp as wp

from .. import so3
from ..validation import choice, positive_int
from . import convergence
from .linear import LinearSolver
from .result import SolveResult
from .tangent import stiffness

#: Newton's default force tolerance (where the round-off floor allows it; else 30 x the floor)
FORCE_TOL = 1e-10
LAMBDA_MIN = 1e-10  # the smallest damping factor tried
MAX_ROTATION = 0.5  # rad: the largest rotation of a frame in one step


class Newton:
    """Newton-Raphson on a ``Scene``'s static residual, float64: the reference solver (module
    docstring). ``solve(state, control, max_iter=None)`` returns a ``SolveResult`` (``rates``: the
    measured orders of convergence); ``protocol.follow`` steps a load with step cutting.
    """

    def __init__(self, scene, tol: float | None = None, disp_tol: float | None = None, max_iter: int = 40,
                 max_halvings: int = 20, tangent: str = "effects"):
        """``tol``: on the force measure (default max(1e-10, 30 x the scene's round-off floor)),
        ``disp_tol``: on the displacement measure and on the correction (default max(1e-12,
        8 x its floor)); the tolerances used are in ``self.tolerances`` and in every result.
        ``max_halvings``: damping reductions per iteration; ``tangent``: 'effects' (each effect's
        own, e.g. the paper's approximate adhesion tangent) or 'exact' (the full Jacobian of the
        same residual: quadratic convergence for every variant)."""
        self.exact = choice("tangent", tangent, ("effects", "exact")) == "exact"
        if scene.model.dtype is not wp.float64:
            raise ValueError("the Newton reference solver needs a float64 model")
        if tol is not None and not tol > 0:
            raise ValueError(f"tol must be > 0; got {tol!r}")
        self.scene = scene
        self.tolerances = convergence.tolerances(scene, tol, disp_tol, force_default=FORCE_TOL,
                                                 force_margin=30.0)
        self.tol = self.tolerances.force
        self.max_iter = positive_int("max_iter", max_iter, 0)
        self.max_halvings = positive_int("max_halvings", max_halvings)
        m = scene.model
        node_dofs = np.repeat(scene.node_free.astype(bool), 3)
        frame_dofs = np.repeat(scene.frame_free.astype(bool), 3)
        self.free = np.flatnonzero(np.concatenate([node_dofs, frame_dofs]))
        # DOF -> length measure (nm per nm, or per rad: the frame length) / L_s, and DOF -> copy
        w = np.concatenate([np.ones(3 * m.n_nodes), np.repeat(m.host["frame_length"], 3)]) / scene.length_scale
        self._w = w[self.free]
        copy = np.concatenate([np.repeat(m.host["node_copy"], 3), np.repeat(m.host["frame_copy"], 3)])
        self._copy = copy[self.free]
        self._measure = convergence.Measure(scene)
        self._levels = _tree_levels(scene)
        self._linear = LinearSolver(scene)

    # ------------------------------------------------------------------ pieces
    def _forces(self, state, control):
        f, tau = self.scene.evaluate_forces(state, control)
        g = np.concatenate([f.numpy().astype(np.float64).ravel(), tau.numpy().astype(np.float64).ravel()])
        return g, self.scene.residual(f, tau)

    def _norm(self, dq) -> float:
        """Root-mean-square of the scaled correction (positions / L_s, rotations x l / L_s)."""
        return float(np.sqrt(np.mean((self._w * dq) ** 2))) if dq.size else 0.0

    def _error(self, dq) -> np.ndarray:
        """Per copy the largest scaled |dq_i| (the correction's error estimate, relative to L_s)."""
        out = np.zeros(self.scene.model.n_copies)
        np.maximum.at(out, self._copy, np.abs(self._w * dq))
        return out

    def _step_cap(self, dq) -> float:
        """The largest a with |a dtheta| <= MAX_ROTATION (rad) and |a dx| <= L_s at every DOF: a
        trust region that keeps trial states sane where the tangent is nearly singular."""
        full = np.zeros(self.scene.model.n_dofs)
        full[self.free] = dq
        dx, dth = self._split(full)
        big = max(float(np.linalg.norm(dth, axis=1).max(initial=0.0)) / MAX_ROTATION,
                  float(np.linalg.norm(dx, axis=1).max(initial=0.0)) / self.scene.length_scale)
        return min(1.0, 1.0 / big) if big > 0 else 1.0

    def _place(self, st, x0, q0, dx, dth, a):
        """st <- (x0, q0) moved by a (dx, dtheta): q <- exp(a dtheta) q0; positions x0 + a dx, or,
        on a tree held at one clamped node per component (``_tree_levels``), rebuilt edge by edge from the
        root with d' = exp(a dtheta_f)(d + a (dd - dtheta_f x d)), which equals d + a dd to first
        order and keeps each edge's strain on its linear prediction for any a: a large rotation
        does not stretch a stiff edge."""
        q = so3.quat_mul(so3.quat_from_rotvec(a * dth), q0)
        st.q.assign(q)
        if self._levels is None:
            st.x.assign(x0 + a * dx)
            return
        h = self.scene.model.host
        i, j, f = h["edge_i"], h["edge_j"], h["edge_frame"]
        d = x0[j] - x0[i]
        th = dth[f]
        d_new = so3.rotate(so3.quat_from_rotvec(a * th), d + a * (dx[j] - dx[i] - np.cross(th, d)))
        x = x0 + a * dx  # the roots (clamped nodes) as prescribed
        for edges, known, new, sign in self._levels:
            x[new] = x[known] + sign[:, None] * d_new[edges]
        st.x.assign(x)

    @staticmethod
    def _reset(st, x0, q0):
        st.x.assign(x0)
        st.q.assign(q0)

    def _move(self, st, x0, q0, dq_free, a):
        """st <- (x0, q0) moved by a x the free-DOF correction dq_free."""
        full = np.zeros(self.scene.model.n_dofs)
        full[self.free] = dq_free
        dx, dth = self._split(full)
        self._place(st, x0, q0, dx, dth, a)

    def _factor(self, K):
        """A solver of K_ff dq = rhs on the free DOFs (one tangent, many right-hand sides;
        ``solvers.linear``), or None if the tangent is singular; the solver returns None for a
        non-finite solution."""
        return self._linear.factor(K)

    def _step(self, K, rhs):
        """Solve K dq = rhs on the free DOFs (``solvers.linear``: O(n) tree elimination, or SuperLU);
        None if the tangent is singular."""
        return self._linear.solve(K, rhs)

    def _split(self, full):
        m = self.scene.model
        return full[: 3 * m.n_nodes].reshape(-1, 3), full[3 * m.n_nodes:].reshape(-1, 3)

    def _check(self, st, control):
        """Both residual measures at ``st``, with the Gershgorin stiffness of ``st``: (met by every
        copy, g, force measure, displacement measure)."""
        self._measure.refresh(st, control)
        f, tau = self.scene.evaluate_forces(st, control)
        g = np.concatenate([f.numpy().astype(np.float64).ravel(), tau.numpy().astype(np.float64).ravel()])
        res, disp = self._measure(f, tau)
        return bool(np.all(np.isfinite(g)) and np.all(self.tolerances.met(res, disp))), g, res, disp

    def _damped_step(self, st, control, x0, q0, dq, solve, lam):
        """Deuflhard's damping (module docstring) from (x0, q0) along dq, starting at ``lam``.
        Returns (lam, g, res, dq_bar) of the accepted step with st moved there, or a message."""
        n_dq = self._norm(dq)
        grown = False
        for _ in range(self.max_halvings + 1):
            self._move(st, x0, q0, dq, lam)
            g, res = self._forces(st, control)
            if not np.all(np.isfinite(g)):
                lam *= 0.5
                if lam < LAMBDA_MIN:
                    break
                continue
            dq_bar = solve(g[self.free])
            if dq_bar is None:
                return "non-finite simplified correction"
            n_bar = self._norm(dq_bar)
            denom = self._norm(dq_bar - (1.0 - lam) * dq)
            mu = 0.5 * n_dq * lam * lam / denom if denom > 0 else np.inf
            if n_bar >= (1.0 - 0.25 * lam) * n_dq:  # restricted monotonicity test failed
                lam = max(min(mu, 0.5 * lam), 0.1 * lam)  # the estimate, but at most a tenth at a time
                if lam < LAMBDA_MIN:
                    break
                continue
            if not grown and lam < 1.0 and min(1.0, mu) >= 4.0 * lam:  # the estimate allows a longer step
                lam, grown = min(1.0, mu), True
                continue
            return lam, g, res, dq_bar
        self._reset(st, x0, q0)
        return f"damping failed: no acceptable step down to a = {LAMBDA_MIN:g} (a singular or folding path?)"

    # ------------------------------------------------------------------ solve
    def solve(self, state, control, max_iter: int | None = None) -> SolveResult:
        """Newton iterations from ``state`` (not modified) to equilibrium under ``control``
        (at most ``max_iter``, default the solver's). A change of the prescribed (clamped) DOFs is
        also tried as a linear predictor, K_ff dq_f = g_f - K_fc dq_c, from ``state`` itself; the
        start with the smaller residual (predictor, or the clamped DOFs moved alone) is taken."""
        max_iter = self.max_iter if max_iter is None else positive_int("max_iter", max_iter, 0)
        t0 = time.perf_counter()
        sc, m = self.scene, self.scene.model
        st = state.copy()
        x_old, q_old = st.positions(), st.rotations()
        sc.apply_constraints(st, control)
        x_new, q_new = st.positions(), st.rotations()
        dc = np.concatenate([(x_new - x_old).ravel(),
                             so3.rotvec_from_quat(so3.quat_mul(q_new, so3.quat_conj(q_old))).ravel()])
        if np.abs(dc).max() > 0.0:
            _, res_plain = self._forces(st, control)  # the clamped DOFs moved alone
            st.x.assign(x_old)
            st.q.assign(q_old)
            g, _ = self._forces(st, control)
            K = stiffness(sc, st, self.exact, control)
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
        g, res = self._forces(st, control)
        history = [float(res.max())]
        message, converged, it, lam, prev, checked = "", False, 0, 1.0, None, False
        disp = err = np.full(m.n_copies, np.nan)
        while True:
            if not np.all(np.isfinite(g)):
                message = "non-finite residual"
                break
            K = stiffness(sc, st, self.exact, control)
            solve = self._factor(K)
            dq = solve(g[self.free]) if solve is not None else None
            if dq is None:
                message = "singular tangent"
                break
            x0, q0 = st.positions(), st.rotations()
            err = self._error(dq)
            if not checked and np.all(err <= self.tolerances.displacement):
                converged, g, res, disp = self._finish(st, control, x0, q0, dq)
                if converged:
                    break
            if it >= max_iter:
                break
            if prev is not None:  # Deuflhard's prediction from the last step
                n_prev, bar_prev, lam_prev = prev
                denom = self._norm(bar_prev - dq) * self._norm(dq)
                lam = min(1.0, n_prev * self._norm(bar_prev) / denom * lam_prev) if denom > 0 else 1.0
                lam = max(lam, LAMBDA_MIN)
            lam = min(lam, self._step_cap(dq))
            found = self._damped_step(st, control, x0, q0, dq, solve, lam)
            it += 1
            if isinstance(found, str):
                message = found
                g, res = self._forces(st, control)
                break
            lam, g, res, dq_bar = found
            history.append(float(res.max()))
            prev = (self._norm(dq), dq_bar, lam)
            checked = lam == 1.0 and np.all(self._error(dq_bar) <= self.tolerances.displacement)
            if checked:  # the simplified correction certifies the new iterate (NLEQ-ERR's test)
                err = self._error(dq_bar)
                converged, g, res, disp = self._finish(st, control, st.positions(), st.rotations(), dq_bar)
                if converged:
                    break
        if not converged and not message:
            message = (f"no convergence in {max_iter} iterations" if it >= max_iter else message)
            if np.all(err <= self.tolerances.displacement):
                message += (f"; the correction is below disp_tol but the residual measures are not below "
                            f"{self.tolerances} (round-off?)")
        return SolveResult(converged=converged, iterations=it, residual=res, method="newton", message=message,
                           history=history, wall_s=time.perf_counter() - t0, state=st,
                           rates=convergence_orders(history), displacement_residual=disp,
                           tolerances=self.tolerances, error_estimate=err)

    def error_estimate(self, state, control) -> np.ndarray:
        """Per copy the largest |K^-1 g| over the free DOFs at ``state`` under ``control`` (positions,
        rotations x frame length, relative to L_s; exact tangent): the first-order distance of any
        state, a relaxation's too, to the discrete equilibrium. inf where the tangent is singular."""
        st = state.copy()
        self.scene.apply_constraints(st, control)
        g, _ = self._forces(st, control)
        solve = self._factor(stiffness(self.scene, st, True, control)) if np.all(np.isfinite(g)) else None
        dq = solve(g[self.free]) if solve is not None else None
        return self._error(dq) if dq is not None else np.full(self.scene.model.n_copies, np.inf)

    def _finish(self, st, control, x0, q0, dq):
        """A correction dq below disp_tol from (x0, q0) = st: the corrected state if it meets the
        residual measures, else st itself if that does. Returns (converged, g, res, disp) with st
        left at the state they belong to."""
        self._move(st, x0, q0, dq, 1.0)
        found = self._check(st, control)
        if not found[0]:
            self._reset(st, x0, q0)
            found = self._check(st, control)
        return found


def _tree_levels(scene):
    """Edges in breadth-first order from the clamped nodes, grouped by depth: [(edges, known node,
    new node, +1 if the edge runs known -> new else -1)], or None unless every component is a tree
    held at exactly one clamped node (then ``Newton._place`` updates positions additively)."""
    m, h = scene.model, scene.model.host
    roots = np.flatnonzero(scene.node_free == 0)
    if m.n_edges != m.n_nodes - len(roots):  # a forest of one tree per root has exactly that many
        return None
    adj = [[] for _ in range(m.n_nodes)]
    for e, (i, j) in enumerate(zip(h["edge_i"], h["edge_j"])):
        adj[i].append((e, j, 1.0))
        adj[j].append((e, i, -1.0))
    seen = np.zeros(m.n_nodes, dtype=bool)
    seen[roots] = True
    frontier, levels = list(roots), []
    while frontier:
        level = [(e, n, other, sign) for n in frontier for e, other, sign in adj[n] if not seen[other]]
        level = list({row[2]: row for row in level}.values())  # a node reached twice: a loop
        for row in level:
            seen[row[2]] = True
        if level:
            a = np.array(level)
            levels.append((a[:, 0].astype(int), a[:, 1].astype(int), a[:, 2].astype(int), a[:, 3]))
        frontier = [row[2] for row in level]
    if not seen.all() or sum(len(lv[0]) for lv in levels) != m.n_edges:
        return None
    return levels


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

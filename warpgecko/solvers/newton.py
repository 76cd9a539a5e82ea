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

Position update (``solvers.placement``, on the device): the linearized step moves nodes along the
tangent of a rotation, so a full step that turns an edge by theta stretches it by theta^2/2 -- in a
nearly inextensible rod a force far above the load, which no line search on the residual, the
energy or the simplified correction accepts (the old residual line search stalled). On a tree held
at one clamped node per component the positions are rebuilt edge by edge from the clamp so that
each edge's strain stays on its linear prediction; other networks update additively.

Pre-smoothing (``presmooth`` sweeps; 0, the default: none): before the first iteration, the nodes whose force
is above ``SMOOTH_FRACTION`` of their copy's largest nodal force are moved alone, x_i += K_ii^-1 f_i
with the 3x3 diagonal blocks of the start's tangent (nonlinear block-Jacobi, a chord iteration;
the smoothing step of nonlinear multigrid, Brandt's FAS), a few sweeps with the forces re-evaluated
between them. The result is kept for a copy only where it lowers the copy's force measure; a copy
that does not converge from the smoothed start (any failure, or its iteration budget spent)
starts again from the start before it, with the whole budget, so that it ends exactly as Newton
without the smoothing would (a smoothed start next to a fold can lie where Newton fails; the
reported iterations count both attempts). Its purpose: a load step's predictor leaves a contact
front a few hundredths of a nm inside the repulsive wall (hundreds of nN on two or three nodes),
and from there the damping crawls; the local correction removes that, and the damped phase is
shorter. It only changes where Newton starts: the equations, the stopping rule and the tolerances
are the same.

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
from ..per_copy import PerCopy
from ..validation import choice, positive_int
from . import convergence
from .linear import LinearSolver
from .placement import Placement
from ..state import State
from .result import NOT_ASKED, SolveResult, copy_mask, joined_reasons
from .tangent import dof_copy, free_dofs, stiffness, tangent_pattern

#: Newton's default force tolerance (where the round-off floor allows it; else 30 x the floor)
FORCE_TOL = 1e-10
LAMBDA_MIN = 1e-10  # the smallest damping factor tried
MAX_ROTATION = 0.5  # rad: the largest rotation of a frame in one step
#: pre-smoothing moves the nodes whose force exceeds this fraction of their copy's largest nodal force
SMOOTH_FRACTION = 0.1


class Newton:
    """Newton-Raphson on a ``Scene``'s static residual, float64: the reference solver (module
    docstring). ``solve(state, control, max_iter=None)`` returns a ``SolveResult`` (``rates``: the
    measured orders of convergence); ``protocol.follow`` steps a load with step cutting.

    The solvers built on Newton's linearization (``pseudo_time.PseudoTime``, ``continuation``) use
    these pieces, all per copy and on the free DOFs where they take a correction dq: ``forces``
    (the full residual g and the force measure), ``check`` (the stopping rule at a state),
    ``factor`` (a tangent's solve, of some copies), ``tangent_control`` (a control whose tangent is of
    some copies only), ``step_cap`` (the trust region), ``move`` (a state moved by
    a dq), ``norm`` and ``correction_error`` (a dq's scaled rms and largest entry), ``finite``,
    ``split`` (a full DOF vector into node and frame rows); and the arrays ``free`` (the free
    DOFs), ``free_copies`` and ``dof_copies`` (each free or each DOF's copy), ``dof_weights``
    (a free DOF's length per unit / L_s), ``diag_slots`` (each DOF group's diagonal tangent
    block), ``linear`` (the ``LinearSolver``).
    """

    def __init__(self, scene, tol: float | None = None, disp_tol: float | None = None, max_iter: int = 40,
                 max_halvings: int = 20, tangent: str = "effects", presmooth: int = 0):
        """``tol``: on the force measure (default max(1e-10, 30 x the scene's round-off floor)),
        ``disp_tol``: on the displacement measure and on the correction (default max(1e-12,
        8 x its floor)); the tolerances used are in ``self.tolerances`` and in every result.
        ``max_halvings``: damping reductions per iteration; ``tangent``: 'effects' (each effect's
        own, e.g. the paper's approximate adhesion tangent) or 'exact' (the full Jacobian of the
        same residual: quadratic convergence for every variant); ``presmooth``: sweeps of the
        pre-smoothing of the start (module docstring; 0: none)."""
        self.presmooth = positive_int("presmooth (pre-smoothing sweeps)", presmooth, 0)
        self.exact = choice("tangent", tangent, ("effects", "exact")) == "exact"
        if scene.model.dtype is not wp.float64:
            raise ValueError("the Newton reference solver needs a float64 model")
        if tol is not None and not np.all(np.asarray(tol) > 0):
            raise ValueError(f"tol must be > 0; got {tol!r}")
        self.scene = scene
        self.tolerances = convergence.tolerances(scene, tol, disp_tol, force_default=FORCE_TOL,
                                                 force_margin=30.0)
        self.tol = self.tolerances.force
        self.max_iter = positive_int("max_iter", max_iter, 0)
        self.max_halvings = positive_int("max_halvings", max_halvings)
        m = scene.model
        self.free, self.free_copies = free_dofs(scene)  # the free DOFs and the copy of each
        self._fixed = np.setdiff1d(np.arange(m.n_dofs), self.free)  # the prescribed (clamped) DOFs
        # DOF -> length measure (nm per nm, or per rad: the frame length) / L_s, and DOF -> copy
        w = np.concatenate([np.ones(3 * m.n_nodes), np.repeat(m.host["frame_length"], 3)]) / scene.length_scale
        self.dof_weights = w[self.free]
        self._per_free = PerCopy(self.free_copies, m.n_copies)  # reductions over each copy's free DOFs
        self.dof_copies = dof_copy(m)  # every DOF's copy
        self._per_dof = PerCopy(self.dof_copies, m.n_copies)  # reductions over each copy's DOFs
        self._count = np.bincount(self.free_copies, minlength=m.n_copies)
        self._measure = convergence.Measure(scene)
        self._placement = Placement(scene)
        self.linear = LinearSolver(scene)
        groups = np.arange(m.n_nodes + m.n_frames)
        self.diag_slots = tangent_pattern(scene).slots_of(groups, groups)  # each DOF group's diagonal block (-1: none)
        self._free_nodes = np.flatnonzero(scene.node_free)
        self._per_free_node = PerCopy(m.host["node_copy"][self._free_nodes], m.n_copies)

    # ------------------------------------------------------------------ pieces (per copy)
    def forces(self, state, control):
        f, tau = self.scene.evaluate_forces(state, control)
        g = np.concatenate([f.numpy().astype(np.float64).ravel(), tau.numpy().astype(np.float64).ravel()])
        return g, self.scene.residual(f, tau)

    def finite(self, g) -> np.ndarray:
        """Per copy: every entry of its part of the full DOF vector g is finite."""
        return self._per_dof.all_finite(g)

    def norm(self, dq) -> np.ndarray:
        """Per copy the root-mean-square of its scaled correction (positions / L_s, rotations x l / L_s)."""
        return np.sqrt(self._per_free.sum((self.dof_weights * dq) ** 2) / np.maximum(self._count, 1))

    def correction_error(self, dq) -> np.ndarray:
        """Per copy the largest scaled |dq_i| (the correction's error estimate, relative to L_s)."""
        return self._per_free.max(np.abs(self.dof_weights * dq))

    def step_cap(self, dq) -> np.ndarray:
        """Per copy the largest a with |a dtheta| <= MAX_ROTATION (rad) and |a dx| <= L_s at every
        DOF: a trust region that keeps trial states sane where the tangent is nearly singular."""
        m = self.scene.model
        full = np.zeros(m.n_dofs)
        full[self.free] = dq
        dx, dth = self.split(full)
        big = np.maximum(m.per_copy("frame").max(np.linalg.norm(dth, axis=1) / MAX_ROTATION),
                         m.per_copy("node").max(np.linalg.norm(dx, axis=1) / self.scene.length_scale))
        return np.where(big > 0, np.minimum(1.0, 1.0 / np.where(big > 0, big, 1.0)), 1.0)

    def move(self, st, x0, q0, dq_free, a, moving):
        """st <- (x0, q0) moved by a (per copy) x the free-DOF correction dq_free, for ``moving``."""
        full = np.zeros(self.scene.model.n_dofs)
        full[self.free] = dq_free
        dx, dth = self.split(full)
        self._placement.apply(st, x0, q0, dx, dth, a, moving)

    def factor(self, K, copies=None):
        """A solver rhs -> (dq_f, ok per copy) of K_ff dq_f = rhs on the free DOFs (one tangent,
        many right-hand sides; ``solvers.linear``, each copy's block on its own); ok is False for
        a copy whose block is singular or whose solution is not finite. ``copies``: the copies
        whose solutions are wanted (default all; the others get dq = 0, ok False)."""
        return self.linear.factor_copies(K, copies)

    @staticmethod
    def tangent_control(control, copies):
        """``control`` for the tangent of the copies ``copies`` (a boolean mask) only: itself where
        that is every copy, else a view of its arrays whose stiffness launches run those copies'
        terms (``Control.for_copies``), so that the copies that converged or failed cost nothing."""
        return control if control is None or np.all(copies) else control.for_copies(copies)

    def split(self, full):
        m = self.scene.model
        return full[: 3 * m.n_nodes].reshape(-1, 3), full[3 * m.n_nodes:].reshape(-1, 3)

    def check(self, st, control, tolerances=None, copies=None):
        """Both residual measures at ``st``, with the Gershgorin stiffness of ``st``: (met per copy,
        of ``tolerances`` (default Newton's own), g, force measure, displacement measure).
        ``copies`` (a boolean mask; default all): the copies whose displacement measure (and so
        ``met``) is wanted: the stiffness is taken for them only; g and the force measure are every
        copy's."""
        self._measure.refresh(st, control if copies is None else self.tangent_control(control, copies))
        f, tau = self.scene.evaluate_forces(st, control)
        g = np.concatenate([f.numpy().astype(np.float64).ravel(), tau.numpy().astype(np.float64).ravel()])
        res, disp = self._measure(f, tau)
        return self.finite(g) & (tolerances or self.tolerances).met(res, disp), g, res, disp

    def _presmooth(self, st, control, K, g, res, moving):
        """The pre-smoothing (module docstring) of the copies ``moving`` at st, whose tangent is K
        and forces (g, res): returns (smoothed per copy, g, res) at st as left (a copy not
        smoothed keeps its positions exactly)."""
        m = self.scene.model
        nodes = self._free_nodes
        slots = self.diag_slots[nodes]
        copy = m.host["node_copy"][nodes]
        ok = slots >= 0
        if not ok.any():
            return np.zeros(m.n_copies, dtype=bool), g, res
        Kd = K.data[np.maximum(slots, 0)]
        with np.errstate(invalid="ignore", over="ignore"):
            det = np.linalg.det(Kd)
        ok &= np.isfinite(det) & (np.abs(det) > 0)
        x0 = st.positions()
        res0 = res
        x = x0.copy()
        for _ in range(self.presmooth):
            f = g[: 3 * m.n_nodes].reshape(-1, 3)[nodes]
            fn = np.where(ok & moving[copy], np.linalg.norm(f, axis=1), 0.0)
            top = self._per_free_node.max(fn)
            sel = (fn > SMOOTH_FRACTION * top[copy]) & (fn > 0)
            if not sel.any():
                break
            x[nodes[sel]] += np.linalg.solve(Kd[sel], f[sel][..., None])[..., 0]
            st.x.assign(x)
            g, res = self.forces(st, control)
        done = moving & self.finite(g) & (res < res0)
        if not np.array_equal(done, moving):
            st.x.assign(np.where(done[m.host["node_copy"]][:, None], x, x0))
            g, res = self.forces(st, control)
        return done, g, res

    def _damped_step(self, st, control, x0, q0, dq, solve, lam, moving):
        """Deuflhard's damping (module docstring) from (x0, q0) along dq, starting at ``lam``, for
        each copy of ``moving`` on its own. Returns (lam, dq_bar, message) per copy with st moved
        to every accepted step, and (g, res) there; a copy with a message failed and is left at
        (x0, q0)."""
        B = self.scene.model.n_copies
        n_dq = self.norm(dq)
        lam = np.where(moving, lam, 0.0)
        pending, grown = moving.copy(), np.zeros(B, dtype=bool)
        tries = np.zeros(B, dtype=np.int64)
        message = [""] * B
        dq_bar = np.zeros_like(dq)
        failed = np.zeros(B, dtype=bool)

        def fail(mask, text):
            for c in np.flatnonzero(mask):
                message[c] = text
            failed[mask] = True
            pending[mask] = False

        damping = f"damping failed: no acceptable step down to a = {LAMBDA_MIN:g} (a singular or folding path?)"
        placed = None  # (a, moving copies, g, res) of the last evaluated placement
        while pending.any():
            fail(pending & (tries > self.max_halvings), damping)
            if not pending.any():
                break
            tries[pending] += 1
            self.move(st, x0, q0, dq, lam, moving & ~failed)
            g, res = self.forces(st, control)
            placed = (lam.copy(), moving & ~failed, g, res)
            finite = self.finite(g)
            nf = pending & ~finite
            lam[nf] *= 0.5
            fail(nf & (lam < LAMBDA_MIN), damping)
            ev = pending & finite
            if not ev.any():
                continue
            bar, ok = solve(g[self.free])
            fail(ev & ~ok, "non-finite simplified correction")
            ev &= ok
            on = ev[self.free_copies]
            dq_bar[on] = bar[on]
            n_bar = self.norm(bar)
            denom = self.norm(bar - (1.0 - lam)[self.free_copies] * dq)
            with np.errstate(divide="ignore", invalid="ignore"):
                mu = np.where(denom > 0, 0.5 * n_dq * lam * lam / np.where(denom > 0, denom, 1.0), np.inf)
            reject = ev & (n_bar >= (1.0 - 0.25 * lam) * n_dq)  # restricted monotonicity test failed
            lam[reject] = np.maximum(np.minimum(mu, 0.5 * lam), 0.1 * lam)[reject]  # at most a tenth at a time
            fail(reject & (lam < LAMBDA_MIN), damping)
            grow = ev & ~reject & ~grown & (lam < 1.0) & (np.minimum(1.0, mu) >= 4.0 * lam)
            lam[grow] = np.minimum(1.0, mu)[grow]  # the estimate allows a longer step
            grown |= grow
            pending &= ~(ev & ~reject & ~grow)  # accepted
        final = moving & ~failed
        if placed is not None and np.array_equal(placed[1], final) and np.array_equal(placed[0][final], lam[final]):
            return lam, dq_bar, message, placed[2], placed[3]  # st is at the accepted steps already
        self.move(st, x0, q0, dq, lam, final)
        return (lam, dq_bar, message) + self.forces(st, control)

    # ------------------------------------------------------------------ solve
    def solve(self, state, control, max_iter: int | None = None, copies=None) -> SolveResult:
        """Newton iterations from ``state`` (not modified) to equilibrium under ``control``
        (at most ``max_iter``, default the solver's), for the copies ``copies`` (a boolean mask;
        default all), each on its own: its own damping, convergence and failure (the tangent is
        block-diagonal; ``SolveResult.copy_*``); a copy that converged or failed stops moving, and
        one copy's iterates do not depend on the others. A change of the prescribed (clamped) DOFs
        is also tried as a linear predictor, K_ff dq_f = g_f - K_fc dq_c, from ``state`` itself;
        per copy, the start with the smaller residual (predictor, or the clamped DOFs moved alone)
        is taken."""
        max_iter = self.max_iter if max_iter is None else positive_int("max_iter", max_iter, 0)
        t0 = time.perf_counter()
        sc, m = self.scene, self.scene.model
        B = m.n_copies
        todo = copy_mask(copies, B)
        st = state.copy()
        x_old, q_old = st.positions(), st.rotations()
        sc.apply_constraints(st, control)
        x_new, q_new = st.positions(), st.rotations()
        dc = np.concatenate([(x_new - x_old).ravel(),
                             so3.spin_between(q_new, q_old).ravel()])
        moved = self._per_dof.any(np.abs(dc) > 0.0)
        pred = todo & moved
        if pred.any():
            _, res_plain = self.forces(st, control)  # the clamped DOFs moved alone
            st.x.assign(x_old)
            st.q.assign(q_old)
            g, _ = self.forces(st, control)
            K = stiffness(sc, st, self.exact, control)
            fixed = self._fixed
            dq, ok = self.linear.solve_copies(K, g[self.free] - K.tocsr()[self.free][:, fixed] @ dc[fixed])
            full = dc.copy()
            use = ok[self.free_copies]
            full[self.free[use]] = dq[use]
            dx, dth = self.split(full)
            self._placement.apply(st, x_old, q_old, dx, dth, np.ones(B), pred)
            g, res = self.forces(st, control)
            plain = ~pred | ~(self.finite(g) & (res < res_plain))  # keep the better start
            st.assign_copies(State(wp.array(x_new, dtype=m.types.vec3, device=m.device),
                                   wp.array(q_new, dtype=m.types.quat, device=m.device), st.v, st.w), m, plain)
        g, res = self.forces(st, control)
        history = [float(res[todo].max())]
        K_start = None  # the start's tangent, where the pre-smoothing left every copy as it was
        start, smoothed = None, np.zeros(B, dtype=bool)  # the start before the pre-smoothing
        smooth = todo & self.finite(g)
        if self.presmooth and smooth.any():
            start = State(wp.array(st.positions(), dtype=m.types.vec3, device=m.device),
                          wp.array(st.rotations(), dtype=m.types.quat, device=m.device), st.v, st.w)
            K_start = stiffness(sc, st, self.exact, control)
            smoothed, g, res = self._presmooth(st, control, K_start, g, res, smooth)
            if smoothed.any():
                K_start = None
        active, converged = todo.copy(), np.zeros(B, dtype=bool)
        reason = ["" if todo[c] else NOT_ASKED for c in range(B)]
        it, lam, checked = np.zeros(B, dtype=np.int64), np.ones(B), np.zeros(B, dtype=bool)
        prev_n, prev_bar, prev_lam, has_prev = np.zeros(B), np.zeros(len(self.free)), np.ones(B), np.zeros(B, bool)
        disp, err = np.full(B, np.nan), np.full(B, np.nan)

        def stop(mask, text):
            for c in np.flatnonzero(mask):
                reason[c] = text
            active[mask] = False

        spent = np.zeros(B, dtype=np.int64)  # iterations from a smoothed start that failed

        def restart(failed):
            """Of the copies ``failed``, those whose start was smoothed start again, once, from the
            start before the smoothing, with the whole iteration budget; returns them."""
            back = failed & smoothed
            smoothed[back] = False
            if back.any():
                st.assign_copies(start, m, back)
                spent[back] += it[back]
                it[back], has_prev[back], checked[back], lam[back] = 0, False, False, 1.0
            return back

        while active.any():
            if restart(active & ~self.finite(g)).any():
                g, res = self.forces(st, control)
            stop(active & ~self.finite(g), "non-finite residual")
            if not active.any():
                break
            K = stiffness(sc, st, self.exact, self.tangent_control(control, active)) if K_start is None else K_start
            K_start = None
            solve = self.factor(K, active)
            dq, ok = solve(g[self.free])
            if restart(active & ~ok).any():
                g, res = self.forces(st, control)
                continue
            stop(active & ~ok, "singular tangent")
            if not active.any():
                break
            dq[~active[self.free_copies]] = 0.0
            x0, q0 = st.positions(), st.rotations()
            err = np.where(active, self.correction_error(dq), err)
            cand = active & ~checked & (err <= self.tolerances.displacement)
            if cand.any():
                met, g, res, disp = self._finish(st, control, x0, q0, dq, cand, disp)
                converged |= met
                active &= ~met
                x0, q0 = st.positions(), st.rotations()
            if restart(active & (it >= max_iter)).any():
                g, res = self.forces(st, control)
                continue
            for c in np.flatnonzero(active & (it >= max_iter)):
                active[c] = False
            if not active.any():
                break
            # Deuflhard's prediction from the last step
            a = active & has_prev
            if a.any():
                denom = self.norm(prev_bar - dq) * self.norm(dq)
                with np.errstate(divide="ignore", invalid="ignore"):
                    guess = np.minimum(1.0, prev_n * self.norm(prev_bar) / np.where(denom > 0, denom, 1.0) * prev_lam)
                lam = np.where(a, np.where(denom > 0, np.maximum(guess, LAMBDA_MIN), 1.0), lam)
            lam = np.where(active, np.minimum(lam, self.step_cap(dq)), lam)
            lam, dq_bar, msg, g, res = self._damped_step(st, control, x0, q0, dq, solve, lam, active)
            it[active] += 1
            failed = active & np.array([bool(t) for t in msg])
            back = restart(failed)
            if back.any():
                failed &= ~back
                g, res = self.forces(st, control)
            for c in np.flatnonzero(failed):
                reason[c] = msg[c]
            stepped = active & ~failed & ~back
            active &= ~failed
            if stepped.any():
                history.append(float(res[stepped].max()))
            on = stepped[self.free_copies]
            prev_bar = np.where(on, dq_bar, prev_bar)
            prev_n = np.where(stepped, self.norm(dq), prev_n)
            prev_lam = np.where(stepped, lam, prev_lam)
            has_prev |= stepped
            err_bar = self.correction_error(dq_bar)
            checked = stepped & (lam == 1.0) & (err_bar <= self.tolerances.displacement)
            if checked.any():  # the simplified correction certifies the new iterate (NLEQ-ERR's test)
                err = np.where(checked, err_bar, err)
                met, g, res, disp = self._finish(st, control, st.positions(), st.rotations(), dq_bar, checked, disp)
                converged |= met
                active &= ~met
        for c in np.flatnonzero(todo & ~converged & ~np.array([bool(t) for t in reason])):
            reason[c] = f"no convergence in {max_iter} iterations" if it[c] >= max_iter else reason[c]
            if err[c] <= self.tolerances.displacement:
                reason[c] += (f"; the correction is below disp_tol but the residual measures are not below "
                              f"{self.tolerances} (round-off?)")
        st.assign_copies(state, m, ~todo)
        it = it + spent
        return SolveResult(converged=bool(converged[todo].all()), iterations=int(it[todo].max()), residual=res,
                           method="newton", message=joined_reasons(reason, todo), history=history,
                           wall_s=time.perf_counter() - t0, state=st, rates=convergence_orders(history),
                           displacement_residual=disp, tolerances=self.tolerances, error_estimate=err,
                           copy_converged=converged, copy_iterations=it, copy_reason=reason)

    def error_estimate(self, state, control) -> np.ndarray:
        """Per copy the largest |K^-1 g| over the free DOFs at ``state`` under ``control`` (positions,
        rotations x frame length, relative to L_s; exact tangent): the first-order distance of any
        state, a relaxation's too, to the discrete equilibrium. inf where the tangent is singular."""
        st = state.copy()
        self.scene.apply_constraints(st, control)
        g, _ = self.forces(st, control)
        dq, ok = self.factor(stiffness(self.scene, st, True, control))(g[self.free])
        ok &= self.finite(g)
        return np.where(ok, self.correction_error(np.where(np.isfinite(dq), dq, 0.0)), np.inf)

    def _finish(self, st, control, x0, q0, dq, copies, disp):
        """For ``copies``, whose correction dq from (x0, q0) = st is below disp_tol: the corrected
        state if it meets the residual measures, else st itself if that does. Returns (met per copy
        of ``copies``, g, res, disp) at st as left (``disp`` updated for ``copies``)."""
        ones = np.ones(self.scene.model.n_copies)
        self.move(st, x0, q0, dq, ones, copies)
        met, g, res, d = self.check(st, control, copies=copies)
        back = copies & ~met
        if back.any():
            self.move(st, x0, q0, dq, ones, copies & met)  # the others back at (x0, q0)
            met2, g, res, d = self.check(st, control, copies=copies)
            met = np.where(back, met2, met)
        return copies & met, g, res, np.where(copies, d, disp)


def convergence_orders(history, floor: float = 1e-11) -> list[float]:
    """Measured orders p_k = log(r_k+1/r_k) / log(r_k/r_k-1) over the asymptotic phase
    (r_k < 1e-2, r_k+1 above the round-off ``floor``): 2 for quadratic convergence, 1 for linear."""
    r = np.asarray(history, dtype=float)
    out = []
    for k in range(1, len(r) - 1):
        a, b, c = r[k - 1], r[k], r[k + 1]
        if np.isfinite(a) and c > floor and c < b < min(a, 1e-2):
            out.append(float(np.log(c / b) / np.log(b / a)))
    return out

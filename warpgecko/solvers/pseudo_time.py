"""Implicit pseudo-time relaxation: the paper's artificial viscosity integrated by backward Euler.

The paper gets its setae through jumps with "a relaxation technique ..., introducing artificial
viscous forces that vanish once equilibrium is reached" (its soft-seta section). ``Relaxation``
integrates that pseudo-dynamics explicitly, which needs about sqrt(cond) iterations per e-fold of
the residual; this solver integrates the overdamped viscous flow

    D dq/dt = g(q)

(g the scene's static residual, ``Newton``'s; D a diagonal viscosity: the absolute row sums of the
tangent K at the step's start, per DOF in its own units) by backward Euler, one linearized solve
per step (K's tree elimination, ``solvers.linear``):

    (D/dt + K) dq = g(q),      q <- q (+) dq   (``Newton``'s placement, with its trust region).

Backward Euler follows the flow down the energy only while D/dt + K is positive definite: with K
indefinite (an unstable configuration, a saddle) a step past dt = 1/|lambda| turns into Newton's
step, which converges onto a saddle as readily as onto a minimum. The tree elimination counts the
negative eigenvalues of every matrix it factors (``TreeSolver.inertia``); a step whose matrix has
one is rejected and dt halved, so that the flow leaves a saddle instead of landing on it (on the
soft seta's first release it had, docs/benchmarks.md). On a network with loops (no tree
elimination) this guard is off.

The pseudo-time step dt is controlled by how well that one linear solve met the implicit equation:
the simplified correction dq' = (D/dt + K)^-1 [g(q (+) dq) - D dq/dt] (the same factorization)
gives theta = |dq'| / |dq| (``Newton``'s scaled norm). A step with theta <= ``theta_max`` is
accepted and dt grows by min(GROWTH, theta_max / (2 theta)); a larger theta, a non-finite force or
a singular matrix rejects the step, and dt shrinks by max(SHRINK, theta_max / (2 theta)). The
viscous term keeps the matrix regular and the path that of the viscous flow while the state passes
unstable configurations (a jump, a first touch, a pad zipping onto the substrate); as the flow
settles dt grows and the steps become Newton's. The viscous forces D dq/dt vanish at the end: a
converged state is an equilibrium of the same discrete equations, checked by the shared stopping
rule (``solvers.convergence``: both measures at or below the solver's tolerances).

Each copy of a batch has its own dt, steps and outcome (the tangent is block-diagonal). A copy
fails, with its reason, after ``max_steps`` steps or when dt falls below DT_MIN.
"""
from __future__ import annotations

import time

import numpy as np

from ..validation import positive, positive_int
from .result import NOT_ASKED, SolveResult, copy_mask, joined_reasons
from .tangent import group_copy, stiffness

DT0 = 1.0  # the first pseudo-time step: D/dt of the order of K's own diagonal
GROWTH = 4.0  # the largest growth of dt after an accepted step
SHRINK = 0.1  # the largest reduction of dt after a rejected step
DT_MIN = 1e-8  # a copy whose dt falls below this gives up
INDEFINITE = 0.5  # the reduction of dt after a step whose matrix D/dt + K was indefinite


class PseudoTime:
    """Backward-Euler pseudo-time relaxation of ``newton.scene`` (module docstring) to
    ``tolerances`` (a ``convergence.Tolerances``), using ``newton``'s residual, linear solver and
    placement. ``solve(state, control, copies=None)`` returns a ``SolveResult`` (method
    'implicit'; iterations: pseudo-time steps, rejected ones included)."""

    def __init__(self, newton, tolerances, max_steps: int = 400, theta_max: float = 0.5):
        self.newton, self.scene = newton, newton.scene
        self.tolerances = tolerances
        self.max_steps = positive_int("max_steps (pseudo-time steps)", max_steps)
        self.theta_max = float(positive("theta_max (accepted contraction of the implicit step)", theta_max))
        if self.theta_max >= 1.0:
            raise ValueError(f"theta_max must lie in (0, 1); got {theta_max!r}")
        self._group_copy = group_copy(self.scene.model)

    def _shifted(self, K, base, D, dt):
        """K's blocks set to ``base`` + diag(D / dt) (dt per copy), in place. Only the diagonal
        blocks are written: ``base`` is a copy of K's blocks, and the solves only read K."""
        diag = self.newton.diag_slots
        has = diag >= 0
        on = diag[has]
        K.data[on] = base[on]
        scale = D.reshape(-1, 3)[has] / dt[self._group_copy[has]][:, None]
        for c in range(3):
            K.data[on, c, c] += scale[:, c]
        return K

    def solve(self, state, control, copies=None) -> SolveResult:
        """Pseudo-time steps from ``state`` (not modified) under ``control`` for the copies
        ``copies`` (a boolean mask; default all), each on its own, until both measures meet the
        tolerances (``converged``) or the copy gives up (``copy_reason``); the others keep
        ``state``."""
        t0 = time.perf_counter()
        nw, sc = self.newton, self.scene
        B = sc.model.n_copies
        todo = copy_mask(copies, B)
        st = state.copy()
        sc.apply_constraints(st, control)
        met, g, res, disp = nw.check(st, control, self.tolerances)
        converged = todo & met
        reason = ["" if todo[c] else NOT_ASKED for c in range(B)]
        active = todo & ~met
        dt, steps = np.full(B, DT0), np.zeros(B, dtype=np.int64)
        free_copy = nw.free_copies
        history, K = [float(res[todo].max())], None

        def give_up(mask, text):
            for c in np.flatnonzero(mask):
                reason[c] = text
            active[mask] = False

        while active.any():
            give_up(active & (steps >= self.max_steps), f"no equilibrium within {self.max_steps} pseudo-time steps")
            give_up(active & (dt < DT_MIN), f"pseudo-time step fell below {DT_MIN:g} (the flow does not settle)")
            if not active.any():
                break
            if K is None:  # the tangent at the current state (reassembled after an accepted step)
                K = stiffness(sc, st, nw.exact, nw.tangent_control(control, active))
                base = K.data.copy()
                D = np.maximum(np.asarray(abs(K).sum(axis=1)).ravel(), np.finfo(float).tiny)
            solve = nw.factor(self._shifted(K, base, D, dt), active)
            dq, ok = solve(g[nw.free])
            tree = nw.linear.tree
            indefinite = active & (tree.inertia != 0) if tree is not None else np.zeros(B, dtype=bool)
            ok &= ~indefinite
            dq[~(active & ok)[free_copy]] = 0.0
            steps[active] += 1
            moving = active & ok
            a = np.minimum(1.0, nw.step_cap(dq))
            x0, q0 = st.positions(), st.rotations()
            nw.move(st, x0, q0, dq, a, moving)
            g_new, res_new = nw.forces(st, control)
            step = a[free_copy] * dq
            bar, ok_bar = solve(g_new[nw.free] - D[nw.free] / dt[free_copy] * step)
            with np.errstate(divide="ignore", invalid="ignore"):
                theta = nw.norm(bar) / nw.norm(step)
            accept = moving & nw.finite(g_new) & ok_bar & (theta <= self.theta_max)
            reject = active & ~accept
            with np.errstate(divide="ignore", invalid="ignore"):
                factor = 0.5 * self.theta_max / theta
            factor = np.where(np.isfinite(factor), factor, SHRINK)
            dt = np.where(accept & (a == 1.0), dt * np.minimum(GROWTH, factor), dt)
            dt = np.where(reject & ~indefinite, dt * np.clip(factor, SHRINK, 0.5), dt)
            dt = np.where(indefinite, dt * INDEFINITE, dt)
            if reject.any():  # the rejected copies back where their step started
                nw.move(st, x0, q0, dq, a, accept)
            if not accept.any():
                continue
            g = np.where(accept[nw.dof_copies], g_new, g)
            res = np.where(accept, res_new, res)
            history.append(float(res[accept].max()))
            K = None
            cand = accept & (res <= self.tolerances.force)
            if cand.any():
                met, _, _, d = nw.check(st, control, self.tolerances, copies=cand)
                disp = np.where(cand, d, disp)
                converged |= cand & met
                active &= ~(cand & met)
        _, _, res, disp = nw.check(st, control, self.tolerances)
        st.assign_copies(state, sc.model, ~todo)
        return SolveResult(converged=bool(converged[todo].all()), iterations=int(steps[todo].max(initial=0)),
                           residual=res, method="implicit", message=joined_reasons(reason, todo), history=history,
                           wall_s=time.perf_counter() - t0, state=st, displacement_residual=disp,
                           tolerances=self.tolerances, copy_converged=converged, copy_iterations=steps,
                           copy_reason=reason)

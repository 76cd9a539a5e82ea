"""Newton from a relaxed state: the reference for problems whose steps Newton alone cannot take.

Relaxation (to a loose tolerance) brings the state next to the equilibrium of the new step, through
first touches and jumps if need be; Newton then converges on exactly the same residual to its own
tolerances. If Newton fails from there, the relaxation continues to the strict tolerances instead,
and the result says which solver finished (``method``). Where the loose relaxation gives up (too
slow for a slender rod, stagnation, non-finite forces) Newton starts from its last state if that
is finite and better than the given one, and the result's message says why the relaxation handed
over.

Optionally (``implicit``, a ``PseudoTime``) the implicit pseudo-time relaxation takes the place of
the loose relaxation: the same artificial viscosity integrated by backward Euler, one linear solve a step where the
explicit relaxation needs about sqrt(cond) iterations per e-fold of the residual; a copy it does
not bring to the loose tolerances within its budget is relaxed as above, from the given state. It
is not used for a copy where a ``stop`` asks where a relaxation is heading (the bisection of a
jump).

Optionally (``newton_first`` iterations > 0) Newton is tried first, from the given state with its
linear predictor: on a smooth branch a small step converges in a few iterations and no relaxation
is run; where it does not converge within that budget (a jump, a first touch), the route above
starts from the given state as if Newton had not been tried.
"""
from __future__ import annotations

import time

import numpy as np

from ..validation import positive_int
from .masses import DEFAULT as DEFAULT_MASSES
from .newton import Newton
from .pseudo_time import PseudoTime
from .relaxation import Relaxation
from .result import NOT_ASKED, SolveResult, copy_mask, joined_reasons


class RelaxThenNewton:
    def __init__(self, loose_relaxation, newton, strict_relaxation=None, newton_first: int = 0, implicit=None):
        self.loose, self.newton, self.strict = loose_relaxation, newton, strict_relaxation
        self.implicit = implicit
        self.scene = newton.scene
        self.newton_first = positive_int("newton_first (Newton iterations tried first)", newton_first, minimum=0)

    @classmethod
    def on(cls, scene, method: str = "viscous", tol: float | None = None, loose_tol: float = 1e-4,
           disp_tol: float | None = None, tangent: str = "effects", max_newton_iter: int = 100,
           newton_first: int = 0, implicit_steps: int = 0, presmooth: int = 0,
           masses: str = DEFAULT_MASSES) -> "RelaxThenNewton":
        """Relaxation (``method``, ``masses``) to the loose tolerances max(tol, loose_tol) on both measures,
        then Newton (``tangent``, its default tolerances); if Newton fails, relaxation to ``tol``
        and ``disp_tol`` (left out: the relaxation's defaults for the scene, ``Relaxation``).
        ``newton_first``: Newton iterations tried before all that; ``implicit_steps``: the budget
        of the implicit pseudo-time relaxation (``PseudoTime``, to the same loose tolerances)
        tried before the loose relaxation (0: not tried); ``presmooth``: Newton's pre-smoothing
        sweeps (``Newton``)."""
        strict = Relaxation(scene, method=method, tol=tol, disp_tol=disp_tol, masses=masses)
        loose = Relaxation(scene, method=method, masses=masses, tol=np.maximum(strict.tolerances.force, loose_tol),
                           disp_tol=np.maximum(strict.tolerances.displacement, loose_tol))
        newton = Newton(scene, max_iter=max_newton_iter, tangent=tangent, presmooth=presmooth)
        steps = positive_int("implicit_steps (pseudo-time steps)", implicit_steps, minimum=0)
        implicit = PseudoTime(newton, loose.tolerances, max_steps=steps) if steps else None
        return cls(loose, newton, strict, newton_first, implicit)

    @property
    def tolerances(self):
        """The tolerances of the solver that finishes a solve: Newton's, or the strict relaxation's."""
        return {"newton": self.newton.tolerances, "relaxation": self.strict.tolerances if self.strict else None}

    def solve(self, state, control, max_iter: int | None = None, copies=None, stop=None,
              newton_only=None, newton_first: int | None = None, stop_copies=None) -> SolveResult:
        """The route for the copies ``copies`` (a boolean mask; default all), each on its own: a
        copy that Newton first converges is done; the others relax (by the implicit relaxation where
        the route has one, the explicit loose relaxation where that does not settle) and go on to
        Newton, and the strict relaxation takes the copies Newton fails on. ``copy_method`` says per copy which
        solvers ran. ``max_iter``: the relaxations' iteration limit; ``stop``: passed to them
        (``Relaxation.solve``): a copy whose loose relaxation it stops ends its solve there, not
        converged, without Newton. ``newton_only`` (a boolean mask; default none): copies whose
        solve is Newton first alone (``newton_first`` iterations, or Newton's own limit where that
        is 0): where it does not converge, the copy ends not converged and is not relaxed.
        ``newton_first``: this solve's Newton iterations tried first (default the route's own).
        ``stop_copies`` (a boolean mask; default all): the copies ``stop`` speaks for (as in
        ``Relaxation.solve``); the implicit relaxation runs only on the others, so that a copy's
        route does not depend on what the other copies of a batch are doing."""
        t0 = time.perf_counter()
        nf = self.newton_first if newton_first is None else positive_int("newton_first", newton_first, minimum=0)
        sc, m = self.scene, self.scene.model
        B = m.n_copies
        todo = copy_mask(copies, B)
        alone = todo & (np.zeros(B, dtype=bool) if newton_only is None else copy_mask(newton_only, B))
        out = state.copy()
        stages = []  # (result, the copies it solved)
        left = todo.copy()
        tried = left.copy() if nf else alone  # the copies Newton first runs on
        if tried.any():
            first = self.newton.solve(state, control, max_iter=nf or None, copies=tried)
            stages.append((first, tried))
            left &= ~first.copy_converged & ~alone
        method = ["newton" if todo[c] and not left[c] else "" for c in range(B)]
        spent = np.zeros(B, dtype=np.int64)  # the preparing stage's iterations (steps)
        prep = [None] * B  # per copy the result that brought it next to the equilibrium
        go = np.zeros(B, dtype=bool)  # the copies Newton takes over
        start = state.copy()
        stoppable = copy_mask(stop_copies, B) & (stop is not None)
        if (left & ~stoppable).any() and self.implicit is not None:
            flow = self.implicit.solve(state, control, copies=left & ~stoppable)
            done = left & ~stoppable & flow.copy_converged
            start.assign_copies(flow.state, m, done)
            for c in np.flatnonzero(done):
                prep[c] = flow
            spent = np.where(done, flow.copy_iterations, spent)
            go |= done
            left &= ~done
        if left.any():
            st0 = state.copy()
            sc.apply_constraints(st0, control)
            res0 = sc.residual(*sc.evaluate_forces(st0, control))
            pre = self.loose.solve(state, control, max_iter=max_iter, copies=left, stop=stop, stop_copies=stoppable)
            stopped = left & ~pre.copy_converged
            if stop is not None and stopped.any():
                stopped &= stoppable & np.array([bool(why) for why in stop(pre.state)])
            else:
                stopped[:] = False
            relaxed = left & ~stopped
            improved = np.isfinite(pre.residual) & (pre.residual < res0)
            start.assign_copies(pre.state, m, relaxed & (pre.copy_converged | improved))
            for c in np.flatnonzero(left):
                prep[c] = pre
            if stopped.any():
                stages.append((pre, stopped))
            spent = np.where(relaxed, pre.copy_iterations, spent)
            go |= relaxed
        if go.any():
            res = self.newton.solve(start, control, copies=go)
            stages.append((res, go.copy()))
            fail = go & ~res.copy_converged
            if fail.any() and self.strict is not None:
                stages.append((self.strict.solve(start, control, max_iter=max_iter, copies=fail, stop=stop,
                                                 stop_copies=stoppable), fail))
        # every copy's state, measures, iterations and reason from the last stage that solved it
        last = np.full(B, -1)
        for k, (_, ran) in enumerate(stages):
            last[ran] = k
        residual, disp = np.full(B, np.nan), np.full(B, np.nan)
        converged, iterations = np.zeros(B, dtype=bool), spent.copy()
        reason = ["" if todo[c] else NOT_ASKED for c in range(B)]
        for k, (r, _) in enumerate(stages):
            mine = last == k
            out.assign_copies(r.state, m, mine)
            residual = np.where(mine, r.residual, residual)
            if r.displacement_residual is not None:
                disp = np.where(mine, r.displacement_residual, disp)
            iterations = np.where(mine, iterations + r.copy_iterations, iterations)
            converged |= mine & r.copy_converged
            for c in np.flatnonzero(mine):
                reason[c] = r.copy_reason[c]
                pre = prep[c]
                if r is pre:
                    method[c] = pre.method
                elif pre is not None:
                    method[c] = f"{pre.method}+{r.method}"
                    if not pre.copy_converged[c]:
                        reason[c] = f"{pre.method} handed over to {r.method} ({pre.copy_reason[c]})" + \
                            (f"; {reason[c]}" if reason[c] else "")
        final = stages[-1][0]
        return SolveResult(converged=bool(converged[todo].all()), iterations=int(iterations[todo].max()),
                           residual=residual, method=method[0] if B == 1 else "route",
                           message=joined_reasons(reason, todo), history=final.history,
                           kinetic_energy=final.kinetic_energy, wall_s=time.perf_counter() - t0, state=out,
                           rates=final.rates, displacement_residual=disp, tolerances=final.tolerances,
                           error_estimate=final.error_estimate, copy_converged=converged, copy_iterations=iterations,
                           copy_reason=reason, copy_method=method)

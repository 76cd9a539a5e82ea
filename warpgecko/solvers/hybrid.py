"""Newton from a relaxed state: the reference for problems whose steps Newton alone cannot take.

Relaxation (to a loose tolerance) brings the state next to the equilibrium of the new step, through
first touches and jumps if need be; Newton then converges on exactly the same residual to its own
tolerances. If Newton fails from there, the relaxation continues to the strict tolerances instead,
and the result says which solver finished (``method``). Where the loose relaxation gives up (too
slow for a slender rod, stagnation, non-finite forces) Newton starts from its last state if that
is finite and better than the given one, and the result's message says why the relaxation handed
over.

Optionally (``newton_first`` iterations > 0) Newton is tried first, from the given state with its
linear predictor: on a smooth branch a small step converges in a few iterations and no relaxation
is run; where it does not converge within that budget (a jump, a first touch), the route above
starts from the given state as if Newton had not been tried.
"""
from __future__ import annotations

import time

import numpy as np

from ..validation import positive_int
from .newton import Newton
from .relaxation import Relaxation
from .result import SolveResult


class RelaxThenNewton:
    def __init__(self, loose_relaxation, newton, strict_relaxation=None, newton_first: int = 0):
        self.loose, self.newton, self.strict = loose_relaxation, newton, strict_relaxation
        self.scene = newton.scene
        self.newton_first = positive_int("newton_first (Newton iterations tried first)", newton_first, minimum=0)

    @classmethod
    def on(cls, scene, method: str = "viscous", tol: float | None = None, loose_tol: float = 1e-4,
           disp_tol: float | None = None, tangent: str = "effects", max_newton_iter: int = 100,
           newton_first: int = 0) -> "RelaxThenNewton":
        """Relaxation (``method``) to the loose tolerances max(tol, loose_tol) on both measures,
        then Newton (``tangent``, its default tolerances); if Newton fails, relaxation to ``tol``
        and ``disp_tol`` (left out: the relaxation's defaults for the scene, ``Relaxation``).
        ``newton_first``: Newton iterations tried before all that."""
        strict = Relaxation(scene, method=method, tol=tol, disp_tol=disp_tol)
        loose = Relaxation(scene, method=method, tol=max(strict.tolerances.force, loose_tol),
                           disp_tol=max(strict.tolerances.displacement, loose_tol))
        return cls(loose, Newton(scene, max_iter=max_newton_iter, tangent=tangent), strict, newton_first)

    @property
    def tolerances(self):
        """The tolerances of the solver that finishes a solve: Newton's, or the strict relaxation's."""
        return {"newton": self.newton.tolerances, "relaxation": self.strict.tolerances if self.strict else None}

    def solve(self, state, control, max_iter: int | None = None, stop=None) -> SolveResult:
        """``max_iter``: the relaxations' iteration limit; ``stop``: passed to them (``Relaxation.solve``):
        a relaxation that it stops ends the solve, not converged."""
        t0 = time.perf_counter()
        if self.newton_first:
            first = self.newton.solve(state, control, max_iter=self.newton_first)
            if first.converged:
                return first
        pre = self.loose.solve(state, control, max_iter=max_iter, stop=stop)
        if stop is not None and not pre.converged and stop(pre.state):
            return pre
        improved = np.all(np.isfinite(pre.residual)) and pre.history and pre.history[-1] < pre.history[0]
        start = pre.state if pre.converged or improved else state
        res = self.newton.solve(start, control)
        if not res.converged and self.strict is not None:
            res = self.strict.solve(start, control, max_iter=max_iter, stop=stop)
        if not pre.converged:
            res.message = f"{pre.method} handed over to {res.method} ({pre.message})" + \
                (f"; {res.message}" if res.message else "")
        res.iterations += pre.iterations
        res.method = f"{pre.method}+{res.method}"
        res.wall_s = time.perf_counter() - t0
        return res

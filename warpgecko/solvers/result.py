"""What a solve returns."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


#: the reason of a copy a solve was not asked to solve (``copies`` mask)
NOT_ASKED = "not solved (not among the copies asked for)"


def copy_mask(copies, n_copies: int) -> np.ndarray:
    """A boolean mask of the copies to solve: None (all) or a boolean array (n_copies,)."""
    if copies is None:
        return np.ones(n_copies, dtype=bool)
    mask = np.asarray(copies)
    if mask.dtype != bool or mask.shape != (n_copies,):
        raise ValueError(f"copies must be None or a boolean mask of shape ({n_copies},); got {mask.dtype} "
                         f"{mask.shape}")
    return mask.copy()


def joined_reasons(reason: list, todo: np.ndarray) -> str:
    """One message from the per-copy reasons of the copies solved: the reason itself for one copy,
    else 'copy c: reason; ...' for those that failed."""
    if len(reason) == 1:
        return reason[0]
    return "; ".join(f"copy {c}: {r}" for c, r in enumerate(reason) if todo[c] and r)


class NotConverged(RuntimeError):
    """Raised where an equilibrium was required and the solver did not reach its tolerance."""


@dataclass
class SolveResult:
    """Outcome of one static solve.

    converged: every copy met the stopping rule (``solvers.convergence``) at the returned state
        (checked there, not lagged); for Newton also its last correction was below the displacement
        tolerance.
    residual: the force measure per copy at the returned state (``Scene.residual``).
    displacement_residual: the displacement measure per copy at the returned state.
    tolerances: the ``Tolerances`` (force, displacement) the solve worked to.
    error_estimate: Newton only: per copy the largest |K^-1 g| over the free DOFs (positions, and
        rotations x frame length) relative to L_s, of the last correction (NaN where not computed).
    history: the largest force measure over copies after each Newton iteration or relaxation chunk.
    kinetic_energy: relaxation only: the fictitious kinetic energy (aJ per unit dt^2) at the start
        and after each chunk, summed over the copies that moved in that chunk; empty for Newton.
    state: the final state; an equilibrium only if ``converged`` (per copy: ``copy_converged``).
    copy_converged, copy_iterations, copy_reason: per copy, whether it converged, its iterations and
        the reason it did not ('' where it did; ``NOT_ASKED`` for a copy the solve was not asked
        to solve). ``converged`` and ``iterations`` are their all and max over the copies solved.
    """

    converged: bool
    iterations: int
    residual: np.ndarray
    method: str
    message: str = ""
    history: list[float] = field(default_factory=list)
    kinetic_energy: list[float] = field(default_factory=list)
    wall_s: float = 0.0
    state: object = None
    rates: list[float] = field(default_factory=list)  # Newton: measured orders of convergence
    displacement_residual: np.ndarray | None = None
    tolerances: object = None
    error_estimate: np.ndarray | None = None
    copy_converged: np.ndarray | None = None  # per copy: it met the stopping rule (False: not solved)
    copy_iterations: np.ndarray | None = None  # per copy: its iterations
    copy_reason: list | None = None  # per copy: why it did not converge ('' if it did)
    copy_method: list | None = None  # per copy: the solvers that ran (the route); None: ``method`` for all

    @property
    def max_residual(self) -> float:
        return float(np.max(self.residual)) if np.size(self.residual) else 0.0

    def require(self) -> "SolveResult":
        """Return self if converged, else raise NotConverged with the message."""
        if not self.converged:
            raise NotConverged(f"{self.method} did not converge: {self.message} "
                               f"(residual {self.max_residual:.3e} after {self.iterations} iterations"
                               f"{'; tolerances ' + str(self.tolerances) if self.tolerances else ''})")
        return self

"""What a solve returns."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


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
    kinetic_energy: relaxation only: the fictitious kinetic energy (aJ per unit dt^2, summed over
        copies) at the start and after each chunk; empty for Newton.
    state: the final state; an equilibrium only if ``converged``.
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

"""Static equilibrium solvers: dynamic relaxation (the main solver) and Newton (the reference)."""
from .hybrid import RelaxThenNewton
from .newton import Newton
from .relaxation import Relaxation
from .result import NotConverged, SolveResult

__all__ = ["Newton", "Relaxation", "RelaxThenNewton", "SolveResult", "NotConverged"]

"""Static equilibrium solvers: dynamic relaxation (the main solver) and Newton (the reference)."""
from .newton import Newton
from .relaxation import Relaxation
from .result import NotConverged, SolveResult

__all__ = ["Newton", "Relaxation", "SolveResult", "NotConverged"]

"""Static equilibrium solvers: dynamic relaxation (the main solver) and Newton (the reference), with
the stopping rule they share (``convergence``), and arc-length continuation through folds
(``continuation``)."""
from .continuation import Continuation
from .convergence import Tolerances
from .hybrid import RelaxThenNewton
from .newton import Newton
from .relaxation import Relaxation
from .result import NotConverged, SolveResult

__all__ = ["Continuation", "Newton", "Relaxation", "RelaxThenNewton", "SolveResult", "NotConverged", "Tolerances"]

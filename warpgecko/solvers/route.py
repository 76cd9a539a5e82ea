"""The solver route of a load protocol, built in one place from its settings.

``solver='relax'``: dynamic relaxation (``method``) to ``tol`` at every step. ``solver='newton'``:
``RelaxThenNewton`` -- Newton first (``newton_first`` iterations from the step's predictor, 0: not
tried), else the implicit pseudo-time relaxation (``solvers.pseudo_time``, at most
``implicit_steps`` steps, 0: not tried) or, where it does not get there, relaxation to the loose
tolerance 1e-4, then Newton (``tangent``, at most ``max_newton_iter`` iterations, its start
pre-smoothed by ``presmooth`` sweeps, 0: not) to its own tolerance, and relaxation to ``tol`` where Newton fails (jumps, first touches). Every scenario and study builds its solver here, from a settings dict such
as the presets' (``warpgecko.gecko.presets``), so that the same settings give the same solver.
"""
from __future__ import annotations

from ..validation import choice
from .convergence import reachable_force_tol
from .hybrid import RelaxThenNewton
from .masses import DEFAULT as DEFAULT_MASSES
from .relaxation import Relaxation

#: the keys of a settings dict that ``solver_route`` takes
ROUTE_KEYS = ("solver", "method", "masses", "tol", "tangent", "newton_first", "max_newton_iter", "implicit_steps",
              "presmooth")


def solver_route(scene, solver: str = "newton", method: str = "viscous", tol: float = 1e-6,
                 tangent: str = "exact", newton_first: int = 0, max_newton_iter: int = 100, implicit_steps: int = 0,
                 presmooth: int = 0, masses: str = DEFAULT_MASSES):
    """The solver for ``scene``: 'relax' (``Relaxation``) or 'newton' (``RelaxThenNewton``).
    ``masses``: the relaxations' fictitious masses ('diagonal' or 'blocks', ``solvers.masses``);
    ``tol``: the relaxation's tolerance on the scene's dimensionless residual; ``tangent``:
    'exact' or 'effects' (each effect's own, e.g. the paper's approximate adhesion tangent). A
    ``tol`` below what the scene's round-off lets the force measure reach (a stiffness contrast) is
    raised to a reachable one with a warning (``convergence.reachable_force_tol``); the solver's
    ``tolerances`` say what it uses."""
    tol = reachable_force_tol(scene, tol)
    if choice("solver", solver, ("relax", "newton")) == "relax":
        return Relaxation(scene, method=method, tol=tol, masses=masses)
    return RelaxThenNewton.on(scene, method=method, masses=masses, tol=tol, tangent=tangent, max_newton_iter=max_newton_iter,
                              newton_first=newton_first, implicit_steps=implicit_steps, presmooth=presmooth)


def route_settings(settings: dict) -> dict:
    """The route's own keys of a settings dict (a preset also holds its mesh and step)."""
    return {k: settings[k] for k in ROUTE_KEYS if k in settings}


def newton_route_settings(route: dict) -> dict:
    """For a results file: the settings that only the Newton route has (``newton_first``,
    ``implicit_steps``, ``presmooth``), each None where ``route`` is relaxation alone."""
    newton = route["solver"] == "newton"
    return {k: route.get(k) if newton else None for k in ("newton_first", "implicit_steps", "presmooth")}

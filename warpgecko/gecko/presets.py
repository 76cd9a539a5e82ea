"""Named accuracy presets for the spatula pull-off (mesh, step and solver route) and the seta's
settings (step, end, route).

The spatula presets were chosen from the accuracy study (``scenarios/accuracy_vs_time.py``: error
in P_max against the 600 + 70 element Newton reference, wall time; its results and the times of
each preset are in README.md and docs/accuracy.md): ``fast`` is the coarsest mesh within 1 % of
the reference, ``default`` the paper's mesh (300 + 35), ``reference`` the reference itself.
"""
from __future__ import annotations

from ..validation import choice, positive, positive_int

# every preset solves by the Newton route (``warpgecko.solvers.route``): Newton first (25
# iterations, exact tangent), else a step brought to 1e-4 by the implicit pseudo-time relaxation (at
# most 400 steps) or, where it does not get there, relaxed (viscous), and Newton; relaxation to tol
# where Newton fails; Newton's start pre-smoothed (3 sweeps, ``solvers.newton``)
_ROUTE = {"solver": "newton", "method": "viscous", "masses": "diagonal", "tol": 1e-6, "tangent": "exact", "newton_first": 25,
          "max_newton_iter": 100, "implicit_steps": 400, "presmooth": 3}
SPATULA = {
    "fast": {"n_pad": 150, "n_shaft": 35, "du": 2.0, **_ROUTE},
    "default": {"n_pad": 300, "n_shaft": 35, "du": 2.0, **_ROUTE},
    "reference": {"n_pad": 600, "n_shaft": 70, "du": 2.0, **_ROUTE},
}

# the seta: the same route with Newton first only at the first solve of every step
# (``newton_first_step``, ``seta_pulloff.SetaConfig``: the continuation of the step's branch), not in
# the release cascades, whose jumps the implicit pseudo-time relaxation (the paper's artificial
# viscosity) lands; explicit relaxation where that does not settle; without Newton's pre-smoothing
# (not verified on the seta: its tip law pulls nodes that a smoothing step could carry past C);
# docs/benchmarks.md compares the routes; displacement step du and end u_max in nm
_SETA_ROUTE = dict(_ROUTE, newton_first=0, newton_first_step=25, implicit_steps=400, presmooth=0)
SETA = {
    "stiff": {"soft": False, "du": 20.0, "u_max": 10000.0, **_SETA_ROUTE},
    "soft": {"soft": True, "du": 100.0, "u_max": 60000.0, **_SETA_ROUTE},
}


def spatula_preset(accuracy: str) -> dict:
    """Settings of ``accuracy`` in ('fast', 'default', 'reference'): mesh (``n_pad``, ``n_shaft``),
    step ``du`` (nm) and the route (``warpgecko.solvers.route.solver_route``)."""
    return dict(SPATULA[choice("accuracy", accuracy, tuple(SPATULA))])


def seta_preset(soft: bool = False) -> dict:
    """Settings of the stiff or the ``soft`` seta: step ``du`` and end ``u_max`` (nm), the route, and
    ``newton_first_step`` (Newton iterations tried first at the first solve of every step)."""
    return dict(SETA["soft" if soft else "stiff"])


def _check_setting(key: str, value):
    """One setting of a spatula preset, checked (ValueError naming it and its range)."""
    if key in ("n_pad", "n_shaft"):
        return positive_int(f"{key} (elements)", value)
    if key in ("newton_first", "max_newton_iter", "implicit_steps", "presmooth"):
        return positive_int(key, value, minimum=0 if key != "max_newton_iter" else 1)
    if key in ("du", "tol"):
        positive(f"{key} ({'nm' if key == 'du' else 'relative residual'})", value)
        return float(value)
    allowed = {"solver": ("relax", "newton"), "method": ("viscous", "kinetic", "fire"), "masses": ("diagonal", "blocks"),
               "tangent": ("effects", "exact")}
    return choice(key, value, allowed[key])


def spatula_settings(accuracy: str, **overrides) -> dict:
    """The preset ``accuracy`` with ``overrides`` (any of its keys: mesh ``n_pad``, ``n_shaft``, step
    ``du`` in nm, the route's ``solver``, ``method``, ``masses``, ``tol``, ``tangent``, ``newton_first``,
    ``max_newton_iter``, ``implicit_steps``, ``presmooth``); ValueError naming an unknown key or a value out of range."""
    s = dict(spatula_preset(accuracy), accuracy=accuracy)
    bad = sorted(set(overrides) - set(SPATULA[accuracy]))
    if bad:
        raise ValueError(f"unknown spatula setting(s) {', '.join(bad)}; known: {', '.join(SPATULA[accuracy])}")
    s.update({k: _check_setting(k, v) for k, v in overrides.items()})
    return s

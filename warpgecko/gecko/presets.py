"""Named accuracy presets for the spatula pull-off: mesh, solver, relaxation tolerance and step.

Chosen from the measurements of scenarios/accuracy_vs_time.py (README.md, docs/accuracy.md), on
the 2-core CPU (2026-12-16): error in P_max against the 600-element Newton reference, wall time of
the pull-off to release. ``fast``: 150 pad elements, 0.29 %, 33 s (the whole scenario 49 s).
``default``: the paper's mesh (300 + 35), 0.021 %, 150 s. ``reference``: 600 + 70 elements, the
reference itself, 413 s. All use the Newton route (``_ROUTE``); relaxation alone
(``solver="relax"``) reaches the same equilibria about 11x slower on the CPU (paper mesh, whole
scenario) and was not measured on a GPU, where it may be the faster route.
"""
from __future__ import annotations

from ..validation import choice

# every preset solves by the Newton route: Newton first (25 iterations, exact tangent), else a step
# relaxed (viscous) to 1e-4 and Newton, relaxation to tol where Newton fails
_ROUTE = {"tol": 1e-6, "du": 2.0, "method": "viscous", "solver": "newton", "tangent": "exact", "newton_first": 25}
SPATULA = {
    "fast": {"n_pad": 150, "n_shaft": 35, **_ROUTE},
    "default": {"n_pad": 300, "n_shaft": 35, **_ROUTE},
    "reference": {"n_pad": 600, "n_shaft": 70, **_ROUTE},
}


def spatula_preset(accuracy: str) -> dict:
    """Settings of ``accuracy`` in ('fast', 'default', 'reference')."""
    return dict(SPATULA[choice("accuracy", accuracy, tuple(SPATULA))])

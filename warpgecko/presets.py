"""Named accuracy presets for the spatula pull-off: mesh, solver, relaxation tolerance and step.

Chosen from the measurements of scenarios/accuracy_vs_time.py (README.md, docs/accuracy.md), on
the 2-core CPU: error in P_max against the 600-element Newton reference, wall time of the pull-off
to release. ``fast``: 150 pad elements, 0.29 %, 51 s. ``default``: the paper's mesh (300 + 35),
0.02 %. ``reference``: 600 + 70 elements, the reference itself (660 s). All use the Newton route
(each step relaxed to 1e-4, then Newton; relaxation alone at jumps): 3-7x faster than relaxation
alone on the CPU at the same accuracy. Relaxation alone (``solver="relax"``) was not measured on
a GPU, where it may be the faster route.
"""
from __future__ import annotations

from .validation import choice

SPATULA = {
    "fast": {"n_pad": 150, "n_shaft": 35, "tol": 1e-6, "du": 2.0, "method": "viscous", "solver": "newton",
             "tangent": "exact", "newton_first": 25},
    "default": {"n_pad": 300, "n_shaft": 35, "tol": 1e-6, "du": 2.0, "method": "viscous", "solver": "newton",
             "tangent": "exact", "newton_first": 25},
    "reference": {"n_pad": 600, "n_shaft": 70, "tol": 1e-6, "du": 2.0, "method": "viscous", "solver": "newton",
             "tangent": "exact", "newton_first": 25},
}


def spatula_preset(accuracy: str) -> dict:
    """Settings of ``accuracy`` in ('fast', 'default', 'reference')."""
    return dict(SPATULA[choice("accuracy", accuracy, tuple(SPATULA))])

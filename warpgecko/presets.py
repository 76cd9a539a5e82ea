"""Named accuracy presets for the spatula pull-off: mesh, relaxation tolerance and step.

Their measured error in P_max and wall time (scenarios/accuracy_vs_time.py) are listed in
README.md and docs/accuracy.md. ``default`` is the paper's mesh.
"""
from __future__ import annotations

from .validation import choice

SPATULA = {
    "fast": {"n_pad": 100, "n_shaft": 35, "tol": 1e-4, "du": 4.0, "method": "viscous"},
    "default": {"n_pad": 300, "n_shaft": 35, "tol": 1e-6, "du": 2.0, "method": "viscous"},
    "reference": {"n_pad": 600, "n_shaft": 70, "tol": 1e-8, "du": 1.0, "method": "viscous"},
}


def spatula_preset(accuracy: str) -> dict:
    """Settings of ``accuracy`` in ('fast', 'default', 'reference')."""
    return dict(SPATULA[choice("accuracy", accuracy, tuple(SPATULA))])

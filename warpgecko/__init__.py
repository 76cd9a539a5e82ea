"""warpgecko: multiscale simulation of gecko seta and spatula adhesion with Warp.

Data flows one way: a builder writes a ``RodNetwork``; ``Model`` holds its static device arrays
(a batch of copies); ``State`` holds positions, rotations and pseudo-velocities; a ``Scene`` is the
model plus its effects and clamps; solvers (``Relaxation``, ``Newton``) map a state to a new state.
Units: nm, nN, GPa (= nN/nm^2), aJ (= nN nm).

The names below are imported on first use (PEP 562), so that ``warpgecko.io`` and the scenarios'
argument checks start without loading Warp and SciPy (a few seconds); ``from warpgecko import
Scene`` works as usual, and type checkers read the imports under ``TYPE_CHECKING``.
"""
from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: public name -> the module that defines it
_WHERE = {
    "Effect": ".effects.base", "Stencil": ".effects.base", "Clamp": ".effects.clamp",
    "PadAdhesion": ".effects.adhesion", "TipLawEffect": ".effects.tip_law", "Tolerances": ".solvers",
    "Elasticity": ".effects.elasticity", "PointLoad": ".effects.loads", "PointMoment": ".effects.loads",
    "ViscousDrag": ".effects.loads", "Model": ".model", "RodNetwork": ".network", "Scene": ".scene",
    "Material": ".sections", "Section": ".sections", "Newton": ".solvers", "NotConverged": ".solvers",
    "Relaxation": ".solvers", "RelaxThenNewton": ".solvers", "SolveResult": ".solvers", "Control": ".state",
    "State": ".state",
}

__all__ = ["Clamp", "Control", "Effect", "Elasticity", "Material", "Model", "Newton", "NotConverged", "PadAdhesion",
           "PointLoad", "PointMoment", "Relaxation", "RelaxThenNewton", "RodNetwork", "Scene", "Section", "SolveResult",
           "State", "Stencil", "TipLawEffect", "Tolerances", "ViscousDrag"]

if TYPE_CHECKING:
    from .effects.adhesion import PadAdhesion
    from .effects.base import Effect, Stencil
    from .effects.clamp import Clamp
    from .effects.elasticity import Elasticity
    from .effects.loads import PointLoad, PointMoment, ViscousDrag
    from .effects.tip_law import TipLawEffect
    from .model import Model
    from .network import RodNetwork
    from .scene import Scene
    from .sections import Material, Section
    from .solvers import Newton, NotConverged, Relaxation, RelaxThenNewton, SolveResult, Tolerances
    from .state import Control, State


def __getattr__(name: str):
    if name in _WHERE:
        value = getattr(import_module(_WHERE[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_WHERE))

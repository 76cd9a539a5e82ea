"""warpgecko: multiscale simulation of gecko seta and spatula adhesion with Warp.

Data flows one way: a builder writes a ``RodNetwork``; ``Model`` holds its static device arrays
(a batch of copies); ``State`` holds positions, rotations and pseudo-velocities; a ``Scene`` is the
model plus its effects and clamps; solvers (``Relaxation``, ``Newton``) map a state to a new state.
Units: nm, nN, GPa (= nN/nm^2), aJ (= nN nm).
"""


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

__version__ = "0.1.0"

__all__ = ["Clamp", "Control", "Effect", "Elasticity", "Material", "Model", "Newton", "NotConverged", "PadAdhesion",
           "PointLoad", "PointMoment", "Relaxation", "RelaxThenNewton", "RodNetwork", "Scene", "Section", "SolveResult",
           "State", "Stencil", "TipLawEffect", "Tolerances", "ViscousDrag"]

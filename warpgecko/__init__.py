"""warpgecko: multiscale simulation of gecko seta and spatula adhesion with Warp.

Data flows one way: a builder writes a ``RodNetwork``; ``Model`` holds its static device arrays
(a batch of copies); ``State`` holds positions, rotations and pseudo-velocities; a ``Scene`` is the
model plus its effects and clamps; solvers (``Relaxation``, ``Newton``) map a state to a new state.
Units: nm, nN, GPa (= nN/nm^2), aJ (= nN nm).
"""


def _kernels_from_source_tree() -> None:
    """Installed, the Warp kernels are the subpackage warpgecko.kernels; in a source checkout they
    are the folder kernels/ beside warpgecko/. Map the latter to the former, so that the checkout
    imports the same way (e.g. ``python -m pytest`` from the repository root)."""
    import importlib.util
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    src = here.parent / "kernels" / "__init__.py"
    if (here / "kernels").is_dir() or "warpgecko.kernels" in sys.modules or not src.is_file():
        return
    spec = importlib.util.spec_from_file_location("warpgecko.kernels", src, submodule_search_locations=[str(src.parent)])
    module = importlib.util.module_from_spec(spec)
    sys.modules["warpgecko.kernels"] = module
    spec.loader.exec_module(module)


_kernels_from_source_tree()
from .effects.base import Effect, Stencil  # noqa: E402
from .effects.clamp import Clamp  # noqa: E402
from .effects.elasticity import Elasticity  # noqa: E402
from .effects.loads import PointLoad, PointMoment, ViscousDrag  # noqa: E402
from .model import Model  # noqa: E402
from .network import RodNetwork  # noqa: E402
from .scene import Scene  # noqa: E402
from .sections import Material, Section  # noqa: E402
from .solvers import Newton, NotConverged, Relaxation, RelaxThenNewton, SolveResult  # noqa: E402
from .state import Control, State  # noqa: E402

__version__ = "0.1.0"

__all__ = ["Clamp", "Control", "Effect", "Elasticity", "Material", "Model", "Newton", "NotConverged", "PointLoad",
           "PointMoment", "Relaxation", "RelaxThenNewton", "RodNetwork", "Scene", "Section", "SolveResult", "State",
           "Stencil",
           "ViscousDrag"]

"""Hard verification scenes for the solvers and their stopping rule (issue 13).

Cantilevers of length L = 1000 nm, E = 2 GPa, nu = 0.2, circular sections, clamped at the origin
(position and cross-section), a dead tip force P = load x EI/L^2 (nN):

* ``mixed``: d = 100 nm, E x ``jump`` (1e6) on one half, the soft half at the root or at the tip;
  P along -z, with EI of the soft half;
* ``straight``: the straight cantilever of ``warpgecko.cantilever`` of diameter d, P along -z; with
  ``diameter_for_ratio`` it is slender (L/r = 1e4: EA L^2/EI = 4e8) or nearly inextensible
  (EA L^2/EI = 1e6);
* ``curved``: a quarter circle of arc length L in the xy-plane, tip force (0.3 P, 0, -P): out of
  its plane, so it bends and twists.

Each builder returns (scene, tip node); force_scale = |P| (nN), length_scale = L (nm).
``default_routes`` names every solver route with its defaults.
"""
from __future__ import annotations

import numpy as np

# the scene-building and solver modules load Warp: imported where used, so that the case names
# (``CASES``) can be read without it (a scenario's flag checks)
from .network import RodNetwork
from .sections import Material, Section
from .validation import positive, positive_int

L = 1000.0  # nm


def diameter_for_ratio(ratio: float) -> float:
    """Circle diameter (nm) whose EA L^2/EI = 16 L^2/d^2 equals ``ratio``."""
    return 4.0 * L / float(np.sqrt(positive("EA L^2/EI", ratio)))


def mixed(n: int, soft_root: bool = True, load: float = 2.0, jump: float = 1e6, d: float = 100.0, device="cpu"):
    """E jumps by ``jump`` at mid-length (n even); the soft half at the root, or at the tip."""
    n = positive_int("n (elements, even)", n, 2)
    if n % 2:
        raise ValueError(f"n (elements, even) must be even so that the jump lies on a node; got {n}")
    sec = Section.circle(d)
    soft, stiff = Material(2.0, 0.2), Material(2.0 * float(positive("jump", jump)), 0.2)
    pts = np.zeros((n + 1, 3))
    pts[:, 0] = np.linspace(0.0, L, n + 1)
    net = RodNetwork()
    first, second = (soft, stiff) if soft_root else (stiff, soft)
    a = net.add_polyline(pts[: n // 2 + 1], sec, first, d1=(0, 0, 1))
    b = net.add_polyline(pts[n // 2:], sec, second, d1=(0, 0, 1), start_node=net.edge_nodes(a[-1])[1])
    net.add_hinge(a[-1], b[0])
    bf = net.add_boundary_frame(a[0])
    return _scene(net, bf, np.array([0.0, 0.0, -load * soft.E * sec.I2 / L**2]), device)


def straight(n: int, d: float = 100.0, load: float = 5.0, device="cpu"):
    """The straight cantilever of diameter d (nm) under P = load x EI/L^2 along -z."""
    from .cantilever import cantilever

    sec = Section.circle(d)
    c = cantilever(n, length=L, tip_force=(0.0, 0.0, -load * 2.0 * sec.I2 / L**2), section=sec, device=device)
    return c.scene, int(c.tip_nodes[0])


def curved(n: int, load: float = 2.0, d: float = 100.0, device="cpu"):
    """Quarter circle of arc length L in the xy-plane; tip force (0.3 P, 0, -P)."""
    n = positive_int("n (elements)", n)
    sec, mat = Section.circle(d), Material(2.0, 0.2)
    t = np.linspace(0.0, np.pi / 2, n + 1)
    R = 2.0 * L / np.pi
    net = RodNetwork()
    e = net.add_polyline(np.column_stack([R * np.sin(t), R * (1 - np.cos(t)), 0 * t]), sec, mat, d1=(0, 0, 1))
    bf = net.add_boundary_frame(e[0])
    P = load * mat.E * sec.I2 / L**2
    return _scene(net, bf, np.array([0.3 * P, 0.0, -P]), device)


def bend45(n: int, load: float = 600.0, device="cpu"):
    """The 45-degree bend (Bathe and Bolourchi 1979): an arc of radius 100 nm over 45 degrees in the
    xy-plane, unit square section, E = 1e7 GPa, nu = 0, a tip force ``load`` (nN) along +z, out of
    its plane (the classic load 600 moves the tip by about half the radius)."""
    n = positive_int("n (elements)", n)
    sec, mat = Section.rectangle(1.0, 1.0, nu=0.0), Material(1e7, 0.0)
    t = np.linspace(0.0, np.pi / 4, n + 1)
    R = 100.0
    net = RodNetwork()
    e = net.add_polyline(np.column_stack([R * np.sin(t), R * (1 - np.cos(t)), 0 * t]), sec, mat, d1=(0, 0, 1))
    bf = net.add_boundary_frame(e[0])
    return _scene(net, bf, np.array([0.0, 0.0, float(positive("load (tip force, nN)", load))]), device,
                  length=R * np.pi / 4)


def _scene(net, boundary_frame, force, device, length: float = L):
    from . import Clamp, Elasticity, Model, PointLoad, Scene

    model = Model(net, device=device)
    tip = net.n_nodes - 1
    scene = Scene(model, [Elasticity(model), PointLoad(model, [tip], force)],
                  [Clamp(model, nodes=[0], frames=[boundary_frame])], force_scale=float(np.linalg.norm(force)),
                  length_scale=length)
    return scene, tip


#: the issue's cases: name -> (builder of n, three mesh levels, the reference mesh)
CASES = {
    "mixed-soft-root": (lambda n: mixed(n, True), [20, 40, 80], 640),
    "mixed-stiff-root": (lambda n: mixed(n, False), [20, 40, 80], 640),
    "slender": (lambda n: straight(n, d=diameter_for_ratio(4e8), load=3.0), [25, 50, 100], 800),
    "inextensible": (lambda n: straight(n, d=diameter_for_ratio(1e6)), [20, 40, 80], 640),
}


def default_routes(scene) -> dict:
    """name -> a solve from the unloaded state to the full load with every default: ``newton``
    (Newton through ``follow`` in 10 load steps), ``route`` (``RelaxThenNewton.on``, one solve),
    ``relax`` (``Relaxation``, one solve). Each returns a SolveResult."""
    from .protocol import follow
    from .solvers import Newton, Relaxation, RelaxThenNewton

    return {
        "newton": lambda: follow(Newton(scene), scene.state(), scene.control(), np.linspace(0.1, 1.0, 10))[-1].result,
        "route": lambda: RelaxThenNewton.on(scene).solve(scene.state(), scene.control()),
        "relax": lambda: Relaxation(scene).solve(scene.state(), scene.control()),
    }

"""A straight cantilever: the engine's demonstration and verification scene.

Clamped at node 0 (position and the boundary frame at the node), loaded at the free end by a dead
force (nN) and/or a dead moment (aJ). Default: L = 1000 nm, circular section d = 100 nm,
E = 2 GPa, nu = 0.2 (a spatula-sized shaft of beta-keratin), axis along +x, d1 along +z.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .effects.clamp import Clamp
from .effects.elasticity import Elasticity
from .effects.loads import PointLoad, PointMoment
from .model import Model
from .network import RodNetwork
from .scene import Scene
from .sections import Material, Section
from .validation import finite, positive, positive_int


@dataclass
class Cantilever:
    scene: Scene
    tip_nodes: np.ndarray  # per copy
    tip_frames: np.ndarray  # frame of the last edge, per copy
    length: float
    EI: float  # bending stiffness about d2 (in-plane bending under a load along d1), nN nm^2

    @property
    def model(self) -> Model:
        return self.scene.model


def cantilever_network(n_elements: int, length: float = 1000.0, section: Section | None = None,
                       material: Material | None = None) -> RodNetwork:
    n = positive_int("n_elements", n_elements)
    L = float(positive("length (nm)", length))
    section = section or Section.circle(100.0)
    material = material or Material(2.0, 0.2)
    net = RodNetwork()
    pts = np.zeros((n + 1, 3))
    pts[:, 0] = np.linspace(0.0, L, n + 1)
    edges = net.add_polyline(pts, section, material, d1=(0.0, 0.0, 1.0))
    net.add_boundary_frame(edges[0])
    return net


def cantilever(n_elements: int = 100, length: float = 1000.0, tip_force=(0.0, 0.0, 0.0), tip_moment=(0.0, 0.0, 0.0),
               section: Section | None = None, material: Material | None = None, copies: int = 1,
               dtype="float64", device=None, force_scale: float | None = None) -> Cantilever:
    """Build the cantilever scene. ``tip_force`` (nN) and ``tip_moment`` (aJ) are dead loads scaled
    by the control's load factor; ``force_scale`` (nN) defaults to the tip force magnitude (or to
    |M|/L for a pure moment)."""
    F, M = finite("tip_force (nN)", tip_force).reshape(3), finite("tip_moment (aJ)", tip_moment).reshape(3)
    net = cantilever_network(n_elements, length, section, material)
    model = Model(net, copies=copies, dtype=dtype, device=device)
    tip_node, tip_frame = net.n_nodes - 1, net.frame_of(net.n_edges - 1)
    clamp = Clamp(model, nodes=[0], frames=[net.n_frames - 1])
    effects = [Elasticity(model)]
    if np.any(F):
        effects.append(PointLoad(model, [tip_node], F))
    if np.any(M):
        effects.append(PointMoment(model, [tip_frame], M))
    tip_nodes = model.each_copy("node", [tip_node]).ravel()
    tip_frames = model.each_copy("frame", [tip_frame]).ravel()
    scale = force_scale or (np.linalg.norm(F) if np.any(F) else (np.linalg.norm(M) / length if np.any(M) else 1.0))
    scene = Scene(model, effects, [clamp], force_scale=scale, length_scale=length)
    s = section or Section.circle(100.0)
    mat = material or Material(2.0, 0.2)
    return Cantilever(scene, tip_nodes, tip_frames, float(length), mat.E * s.I2)

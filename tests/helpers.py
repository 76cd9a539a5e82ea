"""Small builders shared by the tests (CPU, float64)."""
import numpy as np

from warpgecko import Clamp, Elasticity, Material, Model, PointLoad, RodNetwork, Scene, Section
from warpgecko import so3


def branched_network(levels=2, fan=4, length=400.0, n_per_branch=3, d0=120.0, shrink=0.6, spread=0.35):
    """A tree hanging from the origin: a trunk down -z splitting ``fan``-fold ``levels`` times.
    Returns (network, top node, boundary frame of the top, leaf nodes, junction nodes)."""
    net = RodNetwork()
    mat = Material(2.0, 0.2)
    top = net.add_node((0.0, 0.0, 0.0))
    junctions, leaves = [], []

    def grow(start_node, start_pos, direction, level, d):
        pts = start_pos + np.outer(np.linspace(0.0, 1.0, n_per_branch + 1), direction * length)
        edges = net.add_polyline(pts, Section.circle(d), mat, start_node=start_node)
        end = net._edges[edges[-1]][1]
        if level == levels:
            leaves.append(end)
            return edges
        junctions.append(end)
        for k in range(fan):
            phi = 2 * np.pi * (k + 0.25) / fan
            child_dir = direction + spread * np.array([np.cos(phi), np.sin(phi), 0.0])
            child_dir /= np.linalg.norm(child_dir)
            child = grow(end, pts[-1], child_dir, level + 1, d * shrink)
            net.add_hinge(edges[-1], child[0])
        return edges

    trunk = grow(top, np.zeros(3), np.array([0.0, 0.0, -1.0]), 0, d0)
    bf = net.add_boundary_frame(trunk[0])
    return net, top, bf, leaves, junctions


def branched_scene(load=(5.0, 0.0, 2.0), **kw):
    net, top, bf, leaves, junctions = branched_network(**kw)
    model = Model(net, device="cpu")
    clamp = Clamp(model, nodes=[top], frames=[bf])
    effects = [Elasticity(model)]
    if np.any(load):
        effects.append(PointLoad(model, leaves, load))
    return Scene(model, effects, [clamp], force_scale=max(np.linalg.norm(load), 1.0), length_scale=400.0), leaves, junctions


def random_rotations(rng, n, scale):
    return so3.quat_from_rotvec(rng.normal(scale=scale, size=(n, 3)))

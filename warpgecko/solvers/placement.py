"""Newton's placement of a step on the device: a state moved by a (dx, dtheta) per copy.

``Placement(scene).apply(st, x0, q0, dx, dth, a, moving)`` sets st to (x0, q0) moved by a
(dx, dtheta), ``a`` per copy, for the copies ``moving`` (the others keep (x0, q0) exactly):
q <- exp(a dtheta) q0; positions x0 + a dx, or, on a tree held at one clamped node per component,
rebuilt edge by edge from the clamp so that each edge's strain stays on its linear prediction for
any a (``kernels.placement``; why: ``solvers.newton``, its position update). Host inputs (nm, rad)
are written into device buffers (``device.write_from_host``); every kernel launch is recorded once
and replayed.
"""
from __future__ import annotations

import numpy as np
import warp as wp

from ..device import write_from_host
from ..kernels.placement import placement
from .linear import NotATree, node_forest, tree_chains


class Placement:
    """The placement of one scene's steps (module docstring); ``tree``: the chains of the node
    forest (``linear.node_forest``, ``linear.tree_chains``) where every component is a tree held
    at exactly one clamped node, else None (additive positions)."""

    def __init__(self, scene):
        m, h = scene.model, scene.model.host
        dev, t = m.device, m.types
        k = placement(m.dtype)

        def i32(a):
            return wp.array(np.ascontiguousarray(a, dtype=np.int32), dtype=wp.int32, device=dev)

        self._x0, self._dx, self._x = (wp.zeros(m.n_nodes, dtype=t.vec3, device=dev) for _ in range(3))
        self._q0, self._q = (wp.zeros(m.n_frames, dtype=t.quat, device=dev) for _ in range(2))
        self._dth = wp.zeros(m.n_frames, dtype=t.vec3, device=dev)
        self._a = wp.zeros(m.n_copies, dtype=m.dtype, device=dev)
        self._moving = wp.zeros(m.n_copies, dtype=wp.int32, device=dev)
        self._d = wp.zeros(m.n_edges, dtype=t.vec3, device=dev)
        node_copy, frame_copy = i32(h["node_copy"]), i32(h["frame_copy"])

        def rec(kernel, dim, inputs):
            return wp.launch(kernel, dim=dim, device=dev, inputs=inputs, record_cmd=True)

        cmds = [rec(k.rotate_frames, m.n_frames, [self._q0, self._dth, self._a, self._moving, frame_copy, self._q])]
        self.tree = _tree_of(scene)
        if self.tree is None:
            cmds.append(rec(k.shift_nodes, m.n_nodes, [self._x0, self._dx, self._a, self._moving, node_copy, self._x]))
        else:
            parent, order, edge = self.tree
            _, chains, levels = tree_chains(order, parent)
            self.level_sizes = [len(lv) for lv in levels]
            level_first = np.concatenate([[0], np.cumsum(self.level_sizes)[:-1]]).astype(int)
            chain_start = i32(np.concatenate([[0], np.cumsum([len(c) for c in chains])]))
            members = i32([n for c in chains for n in reversed(c)])  # root end first
            level_chains = i32([c for lv in levels for c in lv])
            sign = np.where(h["edge_i"][np.maximum(edge, 0)] == parent, 1.0, -1.0)  # +1: the edge runs parent -> node
            self._rebuild = [rec(k.place, size, [chain_start, members, level_chains, int(first), i32(parent),
                                                 i32(np.maximum(edge, 0)), wp.array(sign, dtype=m.dtype, device=dev),
                                                 self._d, self._x])
                             for size, first in zip(self.level_sizes, level_first)]
            all_moving = wp.ones(m.n_copies, dtype=wp.int32, device=dev)  # the roots (clamped nodes) as prescribed
            cmds.append(rec(k.shift_nodes, m.n_nodes, [self._x0, self._dx, self._a, all_moving, node_copy, self._x]))
            cmds.append(rec(k.edge_vectors, m.n_edges, [self._x0, self._dx, self._dth, self._a, i32(h["edge_i"]),
                                                        i32(h["edge_j"]), i32(h["edge_frame"]), i32(h["edge_copy"]),
                                                        self._d]))
            cmds += self._rebuild
            cmds.append(rec(k.keep_held, m.n_nodes, [self._x0, self._moving, node_copy, self._x]))
        self._cmds = cmds

    def apply(self, st, x0, q0, dx, dth, a, moving) -> None:
        """st.x, st.q <- (x0, q0) (n_nodes x 3 nm, n_frames x 4) moved by a (dx, dth) (n_nodes x 3 nm,
        n_frames x 3 rad), ``a`` per copy, for the copies ``moving`` (a boolean mask)."""
        for buf, host in ((self._x0, x0), (self._q0, q0), (self._dx, dx), (self._dth, dth), (self._a, a),
                          (self._moving, np.asarray(moving, dtype=np.int32))):
            write_from_host(buf, host)
        for cmd in self._cmds:
            cmd.launch()
        wp.copy(st.x, self._x)
        wp.copy(st.q, self._q)

    def rebuild(self, x: np.ndarray, d: np.ndarray) -> np.ndarray:
        """On a tree: x (n_nodes x 3, nm) with the non-root nodes rebuilt from the edge vectors d
        (n_edges x 3, nm), parents first; a new array."""
        write_from_host(self._x, x)
        write_from_host(self._d, d)
        for cmd in self._rebuild:
            cmd.launch()
        return self._x.numpy().copy()


def _tree_of(scene):
    """(parent, order, edge) of the node forest where every component is a tree held at exactly one
    clamped node, else None."""
    try:
        parent, order, edge = node_forest(scene.model, scene.node_free)
    except NotATree:
        return None
    if not np.array_equal(parent < 0, scene.node_free == 0):  # each component rooted at its one clamped node
        return None
    return parent, order, edge

"""Clamp: prescribed positions of chosen nodes and rotations of chosen frames.

The clamped positions are X_ref + u, with u the control's per-copy displacement (nm) when the clamp
``moves`` (a loading protocol changes u step by step), else X_ref. Clamped frames keep their
reference rotation. The reaction is what the clamp applies to the structure at equilibrium:
R = -sum of the other forces on the clamped nodes (nN) and, about the first clamped node of each
copy, M = -sum tau(clamped frames) - sum (x_n - x_0) x f_n (aJ).
"""
from __future__ import annotations

import numpy as np
import warp as wp

from ..kernels.constraints import constraints


class Clamp:
    """Prescribed positions of ``nodes`` and rotations of ``frames``: copy-local indices, the same
    in every copy, or one row per copy (``Model.each_copy``); ``self.nodes`` and ``self.frames``
    hold the global ones. With ``moves`` the clamped positions are X_ref + u with u the control's
    per-copy displacement (nm, ``Control.set_displacement``); else X_ref.
    ``reaction(state, f, tau)`` gives the force (n_copies, 3) nN and moment (n_copies, 3) aJ it
    applies at equilibrium."""

    def __init__(self, model, nodes=(), frames=(), moves: bool = True):
        self.model = model
        self.nodes = np.unique(model.each_copy("node", nodes))
        self.frames = np.unique(model.each_copy("frame", frames))
        if not (self.nodes.size or self.frames.size):
            raise ValueError("a clamp needs at least one node or frame")
        self.moves = moves
        t, dev, h = model.types, model.device, model.host
        self._k = constraints(model.dtype)
        self._nodes = wp.array(self.nodes.astype(np.int32), dtype=wp.int32, device=dev)
        self._frames = wp.array(self.frames.astype(np.int32), dtype=wp.int32, device=dev)
        self._X = wp.array(h["node_X0"][self.nodes].astype(t.np), dtype=t.vec3, device=dev)
        self._q = wp.array(h["frame_q0"][self.frames].astype(t.np), dtype=t.quat, device=dev)
        self._copy = wp.array(h["node_copy"][self.nodes], dtype=wp.int32, device=dev)
        self._zero_u = wp.zeros(model.n_copies, dtype=t.vec3, device=dev)

    def apply(self, state, control) -> None:
        """Write the prescribed values into ``state`` (and zero their velocities)."""
        dev = self.model.device
        if self.nodes.size:
            u = control.displacement if self.moves else self._zero_u
            wp.launch(self._k.prescribe_nodes, dim=len(self.nodes), device=dev,
                      inputs=[self._nodes, self._X, self._copy, u, state.x, state.v])
        if self.frames.size:
            wp.launch(self._k.prescribe_frames, dim=len(self.frames), device=dev,
                      inputs=[self._frames, self._q, state.q, state.w])

    def reaction(self, state, f, tau) -> tuple[np.ndarray, np.ndarray]:
        """Reaction force (n_copies, 3) in nN and moment (n_copies, 3) in aJ, from the forces f, tau
        that all static effects exert at ``state`` (see Scene.evaluate_forces)."""
        h, B = self.model.host, self.model.n_copies
        fn = f.numpy()[self.nodes].astype(np.float64)
        xn = state.x.numpy()[self.nodes].astype(np.float64)
        cn = h["node_copy"][self.nodes]
        R = np.zeros((B, 3))
        M = np.zeros((B, 3))
        np.add.at(R, cn, -fn)
        first = {}
        for k, c in enumerate(cn):
            first.setdefault(int(c), k)
        x0 = np.array([xn[first[int(c)]] for c in cn]) if self.nodes.size else xn
        np.add.at(M, cn, -np.cross(xn - x0, fn))
        if self.frames.size:
            np.add.at(M, h["frame_copy"][self.frames], -tau.numpy()[self.frames].astype(np.float64))
        return R, M

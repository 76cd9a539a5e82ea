"""The tangent of a scene's static equations, from the stencils' exact local Jacobians.

Global DOF numbering: node n, component c -> 3 n + c; frame k -> 3 N + 3 k + c (spatial spins).
Its DOF groups (3 DOFs each): node n -> group n, frame k -> group N + k.
K = -d(generalized force)/d(DOF) (nN/nm, nN/rad, aJ/nm, aJ/rad), block-sparse in 3x3 blocks of
groups: the blocks that any static stencil term touches (``TangentPattern``). Each stencil writes
all its terms' blocks into that layout in one launch (``Stencil.launch_stiffness``).
"""
from __future__ import annotations

import weakref

import numpy as np
import scipy.sparse as sp
import warp as wp

from ..kernels.masses import masses


class TangentPattern:
    """Block-sparse structure of the tangent of ``scene``'s static stencils (3x3 blocks, BSR order:
    by block row, then block column) and, per stencil, the slot of each term's local block (r, b)
    (a device int32 array (n, nb nb))."""

    def __init__(self, scene):
        m = scene.model
        self.scene_stencils = _static_stencils(scene)
        self.n_groups = m.n_nodes + m.n_frames
        keys = []
        for st in self.scene_stencils:
            group = st._workspace()["dof_host"] + m.n_nodes * np.asarray(st.frame_blocks, dtype=np.int64)
            nb = group.shape[1]
            rows = np.repeat(group, nb, axis=1)  # column r nb + b holds the row group of block r
            cols = np.tile(group, (1, nb))  # ... and the column group of block b
            keys.append((rows.astype(np.int64) * self.n_groups + cols).ravel())
        allk = np.unique(np.concatenate(keys)) if keys else np.zeros(0, dtype=np.int64)
        self.keys = allk  # row group * n_groups + column group, sorted
        self.block_rows = allk // self.n_groups
        self.block_cols = allk % self.n_groups
        self.indices = self.block_cols.astype(np.int32)
        self.indptr = np.searchsorted(self.block_rows, np.arange(self.n_groups + 1)).astype(np.int32)
        self.n_blocks = len(allk)
        dev = m.device
        self.slots = [wp.array(np.searchsorted(allk, k).astype(np.int32).reshape(st.n, -1), dtype=wp.int32, device=dev)
                      for st, k in zip(self.scene_stencils, keys)]
        self.zero = wp.zeros(max(3 * self.n_blocks, 1), dtype=m.types.vec3, device=dev)
        self.shape = (m.n_dofs, m.n_dofs)

    def slots_of(self, row_groups, col_groups) -> np.ndarray:
        """Slots of the blocks (row_groups, col_groups) (arrays), -1 where no stencil touches one
        or a group is negative."""
        r, c = np.asarray(row_groups, dtype=np.int64), np.asarray(col_groups, dtype=np.int64)
        out = np.full(r.shape, -1, dtype=np.int32)
        if not self.n_blocks:
            return out
        key = r * self.n_groups + c
        k = np.minimum(np.searchsorted(self.keys, key), self.n_blocks - 1)
        hit = (r >= 0) & (c >= 0) & (self.keys[k] == key)
        out[hit] = k[hit]
        return out

    def assemble(self, state, exact: bool = False, control=None) -> wp.array:
        """The blocks of K at ``state`` under ``control`` (its activations; None: their defaults),
        a new device vec3 array, row c of slot k at 3 k + c."""
        out = wp.zeros_like(self.zero)
        for stencil, slot in zip(self.scene_stencils, self.slots):
            stencil.launch_stiffness(state, slot, self.zero, out, exact, control)
        return out

    def matrix(self, blocks: wp.array) -> sp.bsr_matrix:
        """``blocks`` as a scipy BSR matrix (n_dofs x n_dofs; on the CPU it shares their memory)."""
        data = blocks.numpy()[: 3 * self.n_blocks].reshape(self.n_blocks, 3, 3).astype(np.float64, copy=False)
        return sp.bsr_matrix((data, self.indices, self.indptr), shape=self.shape, blocksize=(3, 3))


_patterns: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _static_stencils(scene) -> list:
    return [stencil for e in scene.effects if e.static for stencil in e.stencils() if stencil.n]


def tangent_pattern(scene) -> TangentPattern:
    """The scene's ``TangentPattern``, built once (again if its static stencils changed)."""
    pat = _patterns.get(scene)
    current = _static_stencils(scene)
    same = pat is not None and len(pat.scene_stencils) == len(current)
    if not (same and all(a is b for a, b in zip(pat.scene_stencils, current))):
        pat = _patterns[scene] = TangentPattern(scene)
    return pat


def group_copy(model) -> np.ndarray:
    """The copy of every DOF group (node n -> group n, frame k -> N + k)."""
    return np.concatenate([model.host["node_copy"], model.host["frame_copy"]])


def dof_copy(model) -> np.ndarray:
    """The copy of every DOF (global numbering: three per group)."""
    return np.repeat(group_copy(model), 3)


def free_dofs(scene) -> tuple[np.ndarray, np.ndarray]:
    """(the free DOFs in the global numbering, the copy of each): the rows and columns of K_ff."""
    free = np.flatnonzero(np.concatenate([np.repeat(scene.node_free.astype(bool), 3),
                                          np.repeat(scene.frame_free.astype(bool), 3)]))
    return free, dof_copy(scene.model)[free]


def stiffness(scene, state, exact: bool = False, control=None) -> sp.bsr_matrix:
    """Sparse tangent K (n_dofs x n_dofs, 3x3 blocks) at ``state`` of all static effects under
    ``control`` (its activations; None: their defaults): each effect's own (possibly approximate)
    tangent, or with ``exact`` the full Jacobian of every stencil. One stiffness launch per stencil
    (``TangentPattern.assemble``)."""
    pat = tangent_pattern(scene)
    return pat.matrix(pat.assemble(state, exact, control))


def gershgorin_masses(scene, state, node_mass, frame_mass, safety: float, dt: float = 1.0, control=None) -> None:
    """Fictitious masses m_i = safety dt^2/4 * (scaled absolute row sum of K at ``state`` under
    ``control``), on the device.

    The row sums add the absolute values of each stencil term's own blocks (an upper bound of the
    assembled K's). Rotations are measured as l theta (l: the frame's length scale), which balances
    the translation-rotation coupling terms of the row sums (see kernels.stencils.add_row_abs).
    Each mass is floored at 1e-12 of its copy's largest, so that it stays positive and a copy's
    masses do not depend on the other copies of a batch, nor on which of them ``control`` runs."""
    m = scene.model
    t, dev = m.types, m.device
    node_rows = wp.zeros(m.n_nodes, dtype=t.vec3, device=dev)
    frame_rows = wp.zeros(m.n_frames, dtype=t.vec3, device=dev)
    for stencil in _static_stencils(scene):
        dof = stencil._workspace()["dof"]
        fb = wp.vec3i(*(list(int(b) for b in stencil.frame_blocks) + [0, 0, 0])[:3])
        wp.launch(stencil.k.add_row_abs, dim=stencil.n * 3 * len(stencil.frame_blocks), device=dev,
                  inputs=[stencil.local_stiffness(state, control=control), stencil.n, dof, fb, m.frame_length,
                          node_rows, frame_rows])
    factor = safety * dt * dt / 4.0
    tiny = float(np.finfo(t.np).tiny)
    floors = []
    for rows, kind in ((node_rows, "node"), (frame_rows, "frame")):
        largest = m.per_copy(kind).max(rows.numpy().reshape(-1, 3).max(axis=1, initial=0.0))
        floors.append(wp.array(np.maximum(factor * largest * 1e-12, tiny).astype(t.np), dtype=m.dtype, device=dev))
    wp.launch(masses(m.dtype).masses_from_rows, dim=m.n_nodes + m.n_frames, device=dev,
              inputs=[node_rows, frame_rows, m.n_nodes, m.dtype(factor), m.node_copy, m.frame_copy, *floors,
                      node_mass, frame_mass])

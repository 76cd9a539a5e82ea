"""The relaxation's fictitious masses, on the device (``kernels.masses``; one 3x3 block per group).

``FictitiousMasses(scene, kind)`` holds, per DOF group (node n -> group n, frame k -> N + k),

* ``stiff``: k_i, the Gershgorin stiffness of the stopping rule's displacement measure
  (``solvers.convergence``; nN/nm, rotations measured as l theta), the same for either kind;
* ``mass``, ``inv_mass``: M_i and M_i^-1 (mat33), ``kind`` 'diagonal' (c_b k_i I, Underwood's:
  the default) or 'blocks' (block Jacobi of the exact tangent, each block scaled by its block
  row's Gershgorin sum; an option: fewer iterations on the paper's spatula, not everywhere,
  docs/benchmarks.md).

Either kind keeps dt^2 lambda_max(M^-1 K) <= 4 / safety_b at dt = 1 for the tangent at the state
they were taken at; ``refresh`` takes them for the copies of a mask only, the others keep theirs.
"""
from __future__ import annotations

import numpy as np
import warp as wp

from ..kernels.copies import copy_where
from ..kernels.masses import masses as mass_kernels
from ..validation import choice
from .tangent import gershgorin_masses, group_copy, tangent_pattern

KINDS = ("diagonal", "blocks")
DEFAULT = "diagonal"
COPY_FLOOR = 1e-12  # a block's eigenvalues are at least this fraction of its copy's largest k_i
#: iterations between refreshes (the relaxation's ``chunk``) that each kind takes by default under
#: viscous damping (``refresh_interval``): the blocks are tight in every direction, so they go stale
#: sooner as the tangent turns and stiffens (a pad nearing the substrate) than the scalar masses,
#: whose slack in the soft directions absorbs it; docs/benchmarks.md has the measurements
REFRESH = {"diagonal": 4000, "blocks": 1000}


def refresh_interval(kind: str, keeps_motion: bool) -> int:
    """Iterations between mass refreshes, the relaxation's default chunk: ``REFRESH[kind]`` for a
    method that keeps its motion across a refresh (viscous damping); a method that restarts from
    rest at every refresh (kinetic damping, FIRE) loses its motion each time, so it keeps the
    longest interval (docs/benchmarks.md)."""
    return REFRESH[kind] if keeps_motion else max(REFRESH.values())


class FictitiousMasses:
    """Masses of ``scene``'s DOF groups (module docstring), refreshed from the tangent at a state."""

    def __init__(self, scene, kind: str = DEFAULT):
        self.scene, self.kind = scene, choice("masses", kind, KINDS)
        m = scene.model
        n, t, dev = m.n_nodes + m.n_frames, m.types, m.device
        self.stiff = wp.ones(n, dtype=m.dtype, device=dev)
        eye = np.broadcast_to(np.eye(3), (n, 3, 3)).astype(t.np)
        self.mass = wp.array(eye, dtype=t.mat33, device=dev)
        self.inv_mass = wp.array(eye, dtype=t.mat33, device=dev)
        self._k = wp.zeros(n, dtype=m.dtype, device=dev)
        self._copy = wp.array(group_copy(m).astype(np.int32), device=dev)
        self._free = wp.array(np.concatenate([scene.node_free, scene.frame_free]).astype(np.int32), device=dev)
        self._scale = wp.zeros(m.n_copies, dtype=m.dtype, device=dev)
        self._mask = wp.zeros(m.n_copies, dtype=wp.int32, device=dev)
        self._energy = wp.zeros(m.n_copies, dtype=m.dtype, device=dev)
        if self.kind == "blocks":
            pat = tangent_pattern(scene)
            groups = np.arange(n)
            diag = pat.slots_of(groups, groups)
            if np.any((diag < 0) & (self._free.numpy() != 0)):
                raise ValueError("masses='blocks' needs a stiffness block on every free node and frame; this "
                                 "scene has a free DOF that no static effect touches (use masses='diagonal')")
            i32 = lambda a: wp.array(np.asarray(a, dtype=np.int32), device=dev)  # noqa: E731
            self._pattern, self._diag = pat, i32(np.maximum(diag, 0))
            self._indptr, self._indices = i32(pat.indptr), i32(pat.indices)
            self._absolute = wp.zeros(n, dtype=t.mat33, device=dev)
            self._root = wp.zeros(n, dtype=t.mat33, device=dev)
            self._largest = wp.zeros(m.n_copies, dtype=m.dtype, device=dev)
            self._rho = wp.zeros(n, dtype=m.dtype, device=dev)

    def refresh(self, state, control, safety: np.ndarray, mask: np.ndarray) -> None:
        """The masses of the copies ``mask`` (bool per copy) from the tangent at ``state`` under
        ``control`` (its running copies' terms), with the stability margins ``safety`` (per copy,
        >= 1): c_b = safety_b / 4."""
        sc, m = self.scene, self.scene.model
        dev, N = m.device, m.n_nodes
        k = mass_kernels(m.dtype)
        gershgorin_masses(sc, state, self._k[:N], self._k[N:], 4.0, control=control)
        self._mask.assign(np.asarray(mask).astype(np.int32))
        self._scale.assign((np.asarray(safety, dtype=float) / 4.0).astype(m.types.np))
        n = self.stiff.shape[0]
        wp.launch(copy_where, dim=n, device=dev, inputs=[self._k, self._copy, self._mask, self.stiff])
        groups = [self._copy, self._mask]
        if self.kind == "diagonal":
            wp.launch(k.diagonal, dim=n, device=dev, inputs=[self.stiff, self._scale, *groups, self.mass, self.inv_mass])
            return
        blocks = self._pattern.assemble(state, exact=True, control=control)
        self._largest.zero_()
        wp.launch(k.largest, dim=n, device=dev, inputs=[self.stiff, *groups, self._largest])
        wp.launch(k.block_roots, dim=n, device=dev,
                  inputs=[blocks, self._diag, self._free, *groups, self._largest, m.dtype(COPY_FLOOR),
                          m.dtype(np.finfo(m.types.np).tiny), self._absolute, self._root])
        wp.launch(k.block_bound, dim=n, device=dev,
                  inputs=[blocks, self._indptr, self._indices, self._free, *groups, self._root, self._rho])
        wp.launch(k.block_masses, dim=n, device=dev,
                  inputs=[self._absolute, self._root, self._free, *groups, self._scale, self._rho, self.mass,
                          self.inv_mass])

    def kinetic_energy(self, v, w, copies: np.ndarray) -> float:
        """1/2 sum v.M v over the nodes and frames (velocities ``v``, spins ``w``) of the copies
        ``copies`` (a boolean mask), with these masses (aJ), reduced per copy on the device."""
        m = self.scene.model
        self._mask.assign(np.asarray(copies).astype(np.int32))
        self._energy.zero_()
        wp.launch(mass_kernels(m.dtype).kinetic_energy, dim=self.stiff.shape[0], device=m.device,
                  inputs=[v, w, m.n_nodes, self.mass, self._copy, self._mask, self._energy])
        return float(self._energy.numpy().astype(np.float64).sum())

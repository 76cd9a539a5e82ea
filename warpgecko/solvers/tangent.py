"""The tangent of a scene's static equations, from the stencils' exact local Jacobians.

Global DOF numbering: node n, component c -> 3 n + c; frame k -> 3 N + 3 k + c (spatial spins).
K = -d(generalized force)/d(DOF) (nN/nm, nN/rad, aJ/nm, aJ/rad).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import warp as wp

from ..kernels.relaxation import relaxation


def _global(model, items, is_frame):
    return 3 * (model.n_nodes + items) if is_frame else 3 * items


def stiffness(scene, state, exact: bool = False) -> sp.csr_matrix:
    """Sparse tangent K (n_dofs x n_dofs) at ``state`` of all static effects: each effect's own
    (possibly approximate) tangent, or with ``exact`` the full Jacobian of every stencil."""
    m = scene.model
    rows, cols, vals = [], [], []
    for e in scene.effects:
        if not e.static:
            continue
        for st in e.stencils():
            if not st.n:
                continue
            dofs = st._workspace()["dof_host"]
            fb = st.frame_blocks
            base = [_global(m, dofs[:, b], fb[b]) for b in range(len(fb))]
            for block, comp, ads in st.jacobian_rows(state, exact):
                r = base[block] + comp
                for b in range(len(fb)):
                    J = ads[b].numpy()[: st.n].astype(np.float64)
                    rows.append(np.repeat(r, 3))
                    cols.append((base[b][:, None] + np.arange(3)).ravel())
                    vals.append(-J.ravel())
    n = m.n_dofs
    if not rows:
        return sp.csr_matrix((n, n))
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))


def gershgorin_masses(scene, state, node_mass, frame_mass, safety: float, dt: float = 1.0) -> None:
    """Fictitious masses m_i = safety dt^2/4 * (scaled absolute row sum of K), on the device.

    Rotations are measured as l theta (l: the frame's length scale), which balances the
    translation-rotation coupling terms of the row sums (see kernels.stencils.add_row_abs)."""
    m = scene.model
    t, dev = m.types, m.device
    node_rows = wp.zeros(m.n_nodes, dtype=t.vec3, device=dev)
    frame_rows = wp.zeros(m.n_frames, dtype=t.vec3, device=dev)
    for e in scene.effects:
        if not e.static:
            continue
        for st in e.stencils():
            if not st.n:
                continue
            dof = st._workspace()["dof"]
            fb = wp.vec3i(*(list(int(b) for b in st.frame_blocks) + [0, 0, 0])[:3])
            for block, comp, ads in st.jacobian_rows(state):
                wp.launch(st.k.add_row_abs, dim=st.n, device=dev,
                          inputs=[ads[0], ads[1], ads[2], dof, fb, block, comp, m.frame_length, node_rows, frame_rows])
    nr, fr = node_rows.numpy().max(initial=0.0), frame_rows.numpy().max(initial=0.0)
    factor = safety * dt * dt / 4.0
    tiny = float(np.finfo(t.np).tiny)
    floor_n = max(factor * float(nr) * 1e-12, tiny)
    floor_f = max(factor * float(fr) * 1e-12, tiny)
    wp.launch(relaxation(m.dtype).masses_from_rows, dim=m.n_nodes + m.n_frames, device=dev,
              inputs=[node_rows, frame_rows, m.n_nodes, m.dtype(factor), m.dtype(floor_n), m.dtype(floor_f),
                      node_mass, frame_mass])

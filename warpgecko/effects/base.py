"""Effects: the terms a scene adds to the equations of its model.

An effect adds generalized forces (nN on nodes, aJ on frames) to the force arrays; a solver loops
over the scene's effects and calls ``apply`` without knowing what they are. An effect that a
scene does not list is never compiled nor launched.

Flags: ``static`` -- the effect belongs to the static equilibrium (Newton's residual); a drag
that vanishes at rest is not static. ``constant`` -- its forces do not depend on the state, so a
relaxation evaluates them once per solve instead of once per iteration.

Most effects are sums of local energy terms (``Stencil``): one ``wp.func`` returns each term's
energy and forces; the forces kernel, the energy, and (by Warp's adjoint) the exact local
Jacobians for Newton's tangent and the relaxation's Gershgorin masses all derive from it.
"""
from __future__ import annotations

import numpy as np
import warp as wp

from ..kernels.stencils import SHAPES, stencil_kernels


class Stencil:
    """Local energy terms of one shape ('edge', 'hinge', 'node') on ``items`` (edge, hinge or node
    indices), evaluated by ``func(params, s, ...)``. ``columns``: the local blocks whose columns the
    tangent keeps (None = all; an effect with an approximate tangent drops some)."""

    def __init__(self, model, shape: str, func, params, items, columns=None, state_fields=None):
        self.model = model
        self.state_fields = dict(state_fields or {})  # params field -> State.aux key, bound per launch
        self.shape = shape
        self.params = params
        self.items = wp.array(np.asarray(items, dtype=np.int32), dtype=wp.int32, device=model.device)
        self.n = len(self.items)
        self.k = stencil_kernels(shape, func, params._cls, model.dtype)
        self.frame_blocks = SHAPES[shape]
        self.columns = columns
        self._work = None

    def bind(self, state) -> None:
        """Point the params' state-owned fields at ``state.aux`` (e.g. each seta tip's branch)."""
        for name, key in self.state_fields.items():
            setattr(self.params, name, state.aux[key])

    def launch_forces(self, state, f, tau) -> None:
        self.bind(state)
        if self.n:
            wp.launch(self.k.forces, dim=self.n, device=self.model.device,
                      inputs=[self.model.topology, self.params, self.items, state.x, state.q, f, tau])

    # ------------------------------------------------------------------ local evaluation
    def _workspace(self):
        if self._work is None:
            t, dev, n = self.model.types, self.model.device, max(self.n, 1)

            def z(dtype):
                return wp.zeros(n, dtype=dtype, device=dev)

            dof = wp.zeros((n, 3), dtype=wp.int32, device=dev)
            if self.n:
                wp.launch(self.k.dofs, dim=self.n, inputs=[self.model.topology, self.items, dof], device=dev)
            self._work = {
                "d": [z(t.vec3) for _ in range(3)], "W": z(self.model.dtype), "g": [z(t.vec3) for _ in range(3)],
                "ad": [z(t.vec3) for _ in range(3)], "aW": z(self.model.dtype), "ag": [z(t.vec3) for _ in range(3)],
                "dof": dof, "dof_host": dof.numpy()[: self.n, : len(self.frame_blocks)],
            }
        return self._work

    def _local_args(self, state):
        self.bind(state)
        w = self._workspace()
        return ([self.model.topology, self.params, self.items, state.x, state.q, *w["d"]], [w["W"], *w["g"]])

    def energies(self, state) -> np.ndarray:
        """Energy of each term (aJ), shape (n,)."""
        if not self.n:
            return np.zeros(0)
        inputs, outputs = self._local_args(state)
        wp.launch(self.k.local, dim=self.n, inputs=inputs, outputs=outputs, device=self.model.device)
        return outputs[0].numpy()[: self.n].astype(np.float64)

    def jacobian_rows(self, state, exact: bool = False):
        """Yield (block, comp, [ad0, ad1, ad2]) per local force component: ad_b[s] holds
        d(force of block, comp)/d(perturbation of block b) for every term s (device arrays).
        The blocks not in ``columns`` are zeroed (an effect's approximate tangent) unless ``exact``."""
        if not self.n:
            return
        w = self._workspace()
        inputs, outputs = self._local_args(state)
        dev = self.model.device
        wp.launch(self.k.local, dim=self.n, inputs=inputs, outputs=outputs, device=dev)
        t = self.model.types
        adj_in = [self.model.topology._cls(), self.params._cls(), None, None, None, *w["ad"]]
        keep = range(len(self.frame_blocks)) if self.columns is None or exact else self.columns
        for block in range(len(self.frame_blocks)):
            for comp in range(3):
                for a in w["ag"]:
                    a.zero_()
                seed = [0.0, 0.0, 0.0]
                seed[comp] = 1.0
                w["ag"][block].fill_(t.vec3(*seed))
                for a in w["ad"]:
                    a.zero_()
                wp.launch(self.k.local, dim=self.n, inputs=inputs, outputs=outputs, adj_inputs=adj_in,
                          adj_outputs=[w["aW"], *w["ag"]], adjoint=True, device=dev)
                for b in range(len(self.frame_blocks)):
                    if b not in keep:
                        w["ad"][b].zero_()
                yield block, comp, w["ad"]


class Effect:
    """Base class; subclasses set the flags, hold a model, and implement ``apply`` or ``stencils``."""

    static = True
    constant = False

    def __init__(self, model):
        self.model = model

    def stencils(self) -> list[Stencil]:
        return []

    def init_state(self, state) -> None:
        """Add the arrays this effect keeps in ``state.aux`` (none by default)."""

    def update_events(self, state) -> int:
        """After a converged solve: switch discrete states (e.g. a tip's attach/release branch);
        returns how many switched (0 by default)."""
        return 0

    def roundoff_floor(self) -> float:
        """Largest force (nN) that round-off alone can leave in this effect's terms at equilibrium
        (0: negligible beside the rod's own); see Scene.roundoff_floor."""
        return 0.0

    def apply(self, state, control, f, tau) -> None:
        """Add this effect's generalized forces at ``state`` to f (nN) and tau (aJ)."""
        for st in self.stencils():
            st.launch_forces(state, f, tau)

    def energy(self, state, control) -> np.ndarray | None:
        """Energy per copy (aJ), or None if the effect has no energy (non-conservative)."""
        sts = self.stencils()
        if not sts:
            return None
        out = np.zeros(self.model.n_copies)
        for st in sts:
            if st.n:
                first = st._workspace()["dof_host"][:, 0]
                copy = self.model.host["frame_copy" if st.frame_blocks[0] else "node_copy"][first]
                np.add.at(out, copy, st.energies(state))
        return out

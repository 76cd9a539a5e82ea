"""Effects: the terms a scene adds to the equations of its model.

An effect adds generalized forces (nN on nodes, aJ on frames) to the force arrays; a solver loops
over the scene's effects and calls ``apply`` without knowing what they are. An effect that a
scene does not list is never compiled nor launched.

Flags: ``static`` -- the effect belongs to the static equilibrium (Newton's residual); a drag
that vanishes at rest is not static. ``constant`` -- its forces do not depend on the state, so a
relaxation evaluates them once per solve instead of once per iteration.

Most effects are sums of local energy terms (``Stencil``): one ``wp.func`` returns each term's
energy and forces; the forces kernel, the energy, and (by Warp's adjoint, one fused launch per
stencil: ``kernels.stencils``) the exact stiffness blocks for Newton's tangent and the
relaxation's Gershgorin masses all derive from it.
"""
from __future__ import annotations

import numpy as np
import warp as wp

from ..kernels.stencils import SHAPES, live_type, stencil_kernels


class Terms:
    """The terms 0 .. n-1 of one launch, the copy of each (``copy``, host), and the terms a launch
    under a control runs (``of``)."""

    def __init__(self, copy, device):
        self.copy = np.asarray(copy)
        self.every = wp.array(np.arange(len(self.copy), dtype=np.int32), dtype=wp.int32, device=device)

    def of(self, control) -> wp.array:
        """The terms (int32, ascending) a launch under ``control`` runs: every one, or those whose
        copy is among the control's ``running`` copies, made once per running set and kept in
        ``control.term_lists``."""
        running = None if control is None else control.running
        if running is None:
            return self.every
        got = control.term_lists.get(id(self))
        if got is None:
            got = control.term_lists[id(self)] = wp.array(np.flatnonzero(running[self.copy]).astype(np.int32),
                                                          dtype=wp.int32, device=self.every.device)
        return got


class Stencil:
    """Local energy terms of one shape ('edge', 'hinge', 'node') on ``items`` (edge, hinge or node
    indices), evaluated by ``func(params, live, s, ...)`` (``kernels.stencils``). ``columns``: the
    local blocks whose columns the tangent keeps (None = all; an effect with an approximate tangent
    drops some). ``opposite``: local blocks (r, r2) whose forces func returns as exact opposites
    for every state (internal forces), so that the tangent computes r's rows only and negates them
    for r2. ``force_rows``: the (block, component) pairs of the only local force components func
    can make nonzero (``kernels.stencils``; the tangent skips the others' rows, exactly zero).
    What a launch reads from the State and the Control is passed with it (``live``):
    ``aux``, the key of a per-term integer array of ``State.aux``, and ``activation``, the name of
    a per-copy activation of the ``Control`` (``Control.activations``; a control without it, or
    none, means the activation's default 1), and the Control's ``hold`` (copies whose terms the
    forces launch skips). A forces launch runs the terms of the Control's ``running`` copies only
    (``terms``; all terms where it is None)."""

    def __init__(self, model, shape: str, func, params, items, columns=None, aux: str | None = None,
                 activation: str | None = None, opposite=None, force_rows=None):
        self.model = model
        self.aux, self.activation = aux, activation
        self.shape = shape
        self.params = params
        self.items = wp.array(np.asarray(items, dtype=np.int32), dtype=wp.int32, device=model.device)
        self.n = len(self.items)
        self.force_rows = None if force_rows is None else tuple((int(b), int(c)) for b, c in force_rows)
        self.k = stencil_kernels(shape, func, params._cls, model.dtype,
                                 None if opposite is None else tuple(int(b) for b in opposite), self.force_rows)
        self.frame_blocks = SHAPES[shape]
        self.columns = columns
        self._work = None
        self._no_aux = wp.zeros(1, dtype=wp.int32, device=model.device)
        self._ones = wp.ones(model.n_copies, dtype=model.dtype, device=model.device)
        self._no_hold = wp.zeros(model.n_copies, dtype=wp.int32, device=model.device)
        self._terms = Terms(model.host[f"{shape}_copy"][np.asarray(items, dtype=np.int64)] if self.n else
                            np.zeros(0, dtype=np.int32), model.device)
        self._live = None  # (aux, act, hold, the Live struct holding them)

    def live(self, state, control=None):
        """The per-launch inputs from ``state`` and ``control`` (``kernels.stencils.live_type``).
        The last struct is reused while it would hold the same three arrays (it keeps them, so an
        array it names cannot be freed and another take its place)."""
        aux = state.aux[self.aux] if self.aux is not None else self._no_aux
        act = control.activations.get(self.activation) if control is not None and self.activation else None
        act = self._ones if act is None else act
        hold = control.hold if control is not None else None
        hold = self._no_hold if hold is None else hold
        last = self._live
        if last is not None and last[0] is aux and last[1] is act and last[2] is hold:
            return last[3]
        lv = live_type(self.model.dtype)()
        lv.aux, lv.act, lv.hold = aux, act, hold
        self._live = (aux, act, hold, lv)
        return lv

    def terms(self, control=None) -> wp.array:
        """The terms a forces launch under ``control`` runs (``Terms.of``)."""
        return self._terms.of(control)

    def launch_forces(self, state, f, tau, control=None) -> None:
        terms = self.terms(control)
        if terms.shape[0]:
            wp.launch(self.k.forces, dim=terms.shape[0], device=self.model.device,
                      inputs=[self.model.topology, self.params, self.live(state, control), self.items, terms,
                              state.x, state.q, f, tau])

    # ------------------------------------------------------------------ local evaluation
    def _workspace(self):
        if self._work is None:
            t, dev, n = self.model.types, self.model.device, max(self.n, 1)
            nb = len(self.frame_blocks)

            def z(dtype, size=n):
                return wp.zeros(size, dtype=dtype, device=dev)

            dof = wp.zeros((n, 3), dtype=wp.int32, device=dev)
            if self.n:
                wp.launch(self.k.dofs, dim=self.n, inputs=[self.model.topology, self.items, dof], device=dev)
            rows = n * self.k.rows
            self._work = {
                "d": [z(t.vec3) for _ in range(3)], "W": z(self.model.dtype), "g": [z(t.vec3) for _ in range(3)],
                "dof": dof, "dof_host": dof.numpy()[: self.n, :nb],
                # the fused stiffness launch: its outputs, their adjoint seed (-1: K = -J) and the
                # slot map of the terms' own blocks (term s, block (r, b) -> (s nb + r) nb + b)
                "rows": z(self.model.dtype, rows), "seed": wp.full(rows, -1.0, dtype=self.model.dtype, device=dev),
                "own_slot": wp.array(np.arange(n * nb * nb, dtype=np.int32).reshape(n, nb * nb), dtype=wp.int32,
                                     device=dev),
                "own_zero": z(t.vec3, 3 * n * nb * nb),
                "adj_structs": (self.model.topology._cls(), self.params._cls(), live_type(self.model.dtype)()),
            }
        return self._work

    def _local_args(self, state, control):
        w = self._workspace()
        return ([self.model.topology, self.params, self.live(state, control), self.items, state.x, state.q, *w["d"]],
                [w["W"], *w["g"]])

    def energies(self, state, control=None) -> np.ndarray:
        """Energy of each term (aJ), shape (n,)."""
        if not self.n:
            return np.zeros(0)
        inputs, outputs = self._local_args(state, control)
        wp.launch(self.k.local, dim=self.n, inputs=inputs, outputs=outputs, device=self.model.device)
        return outputs[0].numpy()[: self.n].astype(np.float64)

    def launch_stiffness(self, state, slot, zero, out, exact: bool = False, control=None) -> None:
        """Add every term's stiffness blocks K_rb = -d(force of local block r)/d(perturbation of
        local block b) (nN/nm, nN/rad = aJ/nm, aJ/rad; 3x3, spatial components) into ``out``, in
        one adjoint launch: block (r, b) of term s goes to block ``slot[s, r nb + b]`` of ``out``
        (a vec3 array holding row c of block k at 3 k + c; ``zero``: a zero array of its size).
        The columns of blocks not in ``columns`` are left out (an effect's approximate tangent)
        unless ``exact``. Only the terms of the control's running copies are launched (``terms``):
        the other copies' blocks are left as they are in ``out``."""
        if not self.n:
            return
        w = self._workspace()
        nb = len(self.frame_blocks)
        keep = [1.0 if (self.columns is None or exact or b in self.columns) else 0.0 for b in range(nb)]
        keep = self.model.types.vec3(*(keep + [0.0] * (3 - nb)))
        topo_adj, params_adj, live_adj = w["adj_structs"]
        terms = self.terms(control)
        if not terms.shape[0]:
            return
        wp.launch(self.k.stiffness, dim=terms.shape[0] * self.k.rows, device=self.model.device,
                  inputs=[self.model.topology, self.params, self.live(state, control), self.items, terms, state.x,
                          state.q, keep, slot, zero],
                  outputs=[w["rows"]],
                  adj_inputs=[topo_adj, params_adj, live_adj, None, None, None, None, self.model.types.vec3(), None,
                              out],
                  adj_outputs=[w["seed"]], adjoint=True)

    def local_stiffness(self, state, exact: bool = False, control=None):
        """Every term's own stiffness blocks (see ``launch_stiffness``), a device vec3 array: row c of
        block (r, b) of term s at 3 ((s nb + r) nb + b) + c."""
        w = self._workspace()
        out = wp.zeros_like(w["own_zero"])
        self.launch_stiffness(state, w["own_slot"], w["own_zero"], out, exact, control)
        return out


class Effect:
    """Base class; subclasses set the flags, hold a model, and implement ``apply`` or ``stencils``."""

    static = True
    constant = False
    #: per-copy activations this effect reads from the Control: name -> default (Scene.control)
    activations: dict = {}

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

    def roundoff_floor(self):
        """Largest force (nN) that round-off alone can leave in this effect's terms at equilibrium
        (0: negligible beside the rod's own), one value or one per copy; see Scene.roundoff_floors."""
        return 0.0

    def apply(self, state, control, f, tau) -> None:
        """Add this effect's generalized forces at ``state`` to f (nN) and tau (aJ)."""
        for stencil in self.stencils():
            stencil.launch_forces(state, f, tau, control)

    def energy(self, state, control) -> np.ndarray | None:
        """Energy per copy (aJ), or None if the effect has no energy (non-conservative)."""
        stencils = self.stencils()
        if not stencils:
            return None
        out = np.zeros(self.model.n_copies)
        for stencil in stencils:
            if stencil.n:
                first = stencil._workspace()["dof_host"][:, 0]
                copy = self.model.host["frame_copy" if stencil.frame_blocks[0] else "node_copy"][first]
                np.add.at(out, copy, stencil.energies(state, control))
        return out

"""Applied loads: dead point forces and moments (scaled by the control's load factor) and viscous
drag for pseudo-dynamics."""
from __future__ import annotations

import numpy as np
import warp as wp

from ..kernels.loads import drag, scaled_load
from ..validation import finite, positive
from .base import Effect, Terms


class _Scaled(Effect):
    """value[s] * load_factor[copy] added to the ``target`` items (state-independent). ``items``:
    copy-local indices (``Model.each_copy``); ``values``: one vec3, one per item, or an
    (n_copies, n_items, 3) array with each copy's own."""

    constant = True
    target = "node"
    unit = "nN"

    def __init__(self, model, items, values):
        super().__init__(model)
        local = np.atleast_1d(np.asarray(items, dtype=np.int64))
        if local.size == 0:
            raise ValueError(f"{type(self).__name__} needs at least one {self.target}")
        glob = model.each_copy(self.target, local)
        v = finite(f"{type(self).__name__} value", values)
        if v.shape in ((3,), (glob.shape[1], 3), glob.shape + (3,)):
            vals = np.broadcast_to(v, glob.shape + (3,)).reshape(-1, 3)
        else:
            raise ValueError(f"{type(self).__name__} value must be one vector of shape (3,), one per "
                             f"{self.target}, shape ({glob.shape[1]}, 3), or one per copy and {self.target}, shape "
                             f"{glob.shape + (3,)}, in {self.unit}; got shape {np.shape(values)}")
        idx = glob.ravel()
        t, dev = model.types, model.device
        self.items = wp.array(idx.astype(np.int32), dtype=wp.int32, device=dev)
        self.values = wp.array(vals.astype(t.np), dtype=t.vec3, device=dev)
        self._terms = Terms(model.host[f"{self.target}_copy"][idx], dev)
        self.copy = wp.array(self._terms.copy, dtype=wp.int32, device=dev)
        self._k = scaled_load(model.dtype)

    def apply(self, state, control, f, tau) -> None:
        """Adds the loads of the control's running copies (``Terms.of``)."""
        terms = self._terms.of(control)
        if terms.shape[0]:
            wp.launch(self._k, dim=terms.shape[0], device=self.model.device,
                      inputs=[terms, self.items, self.values, self.copy, control.load_factor,
                              f if self.target == "node" else tau])


class PointLoad(_Scaled):
    """Dead forces (nN) on ``items`` (n copy-local node indices, ``Model.each_copy``), times the
    control's per-copy load factor: ``values`` one force of shape (3,) for every node, one per node
    (n, 3), or one per copy and node (n_copies, n, 3). A value of another shape is refused by name."""

    target = "node"
    unit = "nN"


class PointMoment(_Scaled):
    """Dead moments (aJ, spatial components) on ``items`` (copy-local frame indices), times the
    control's per-copy load factor: ``values`` of shape (3,), (n, 3) or (n_copies, n, 3), as for
    ``PointLoad``."""

    target = "frame"
    unit = "aJ"


class ViscousDrag(Effect):
    """f = -c v on nodes (c in nN per unit pseudo-velocity): dissipation for pseudo-dynamics only;
    it vanishes at rest, so it is not part of the static equations."""

    static = False

    def __init__(self, model, coefficient, nodes=None):
        """``nodes``: copy-local indices (``Model.each_copy``), default all nodes."""
        super().__init__(model)
        idx = np.arange(model.n_nodes) if nodes is None else model.each_copy("node", nodes).ravel()
        c = np.broadcast_to(positive("drag coefficient c", coefficient), idx.shape)
        self.items = wp.array(idx.astype(np.int32), dtype=wp.int32, device=model.device)
        self.coeff = wp.array(c.astype(model.types.np), dtype=model.dtype, device=model.device)
        self._terms = Terms(model.host["node_copy"][idx], model.device)
        self._k = drag(model.dtype)

    def apply(self, state, control, f, tau) -> None:
        """Adds the drag on the nodes of the control's running copies (``Terms.of``)."""
        terms = self._terms.of(control)
        if terms.shape[0]:
            wp.launch(self._k, dim=terms.shape[0], inputs=[terms, self.items, self.coeff, state.v, f],
                      device=self.model.device)

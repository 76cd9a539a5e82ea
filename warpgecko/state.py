"""State (what a solver changes) and Control (what a loading protocol prescribes)."""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import warp as wp

from .kernels.copies import copy_where


@dataclass
class State:
    """Node positions x (nm), frame rotations q (unit quaternions x, y, z, w), pseudo-velocities
    v (nm per unit time) and w (rad per unit time), and effect-owned arrays ``aux`` (e.g. the
    attach/release state of each seta tip)."""

    x: wp.array
    q: wp.array
    v: wp.array
    w: wp.array
    aux: dict[str, wp.array] = field(default_factory=dict)

    def copy(self) -> "State":
        return self.to(self.x.device)

    def to(self, device) -> "State":
        """A copy of this state (``aux`` included) on ``device`` (a Warp device or its name)."""
        return State(*(wp.clone(a, device=device) for a in (self.x, self.q, self.v, self.w)),
                     {k: wp.clone(a, device=device) for k, a in self.aux.items()})

    def assign(self, other: "State") -> None:
        """Copy the values of ``other`` into this state's arrays (same shapes)."""
        for a, b in ((self.x, other.x), (self.q, other.q), (self.v, other.v), (self.w, other.w)):
            wp.copy(a, b)
        for k, a in other.aux.items():
            if k in self.aux:
                wp.copy(self.aux[k], a)
            else:
                self.aux[k] = wp.clone(a)

    def assign_copies(self, other: "State", model, copies: np.ndarray) -> None:
        """Copy x, q, v, w of the copies ``copies`` (boolean mask per copy) of ``model`` from
        ``other`` into this state (a solver's, on the model's device), by a kernel there
        (``kernels.copies``; ``other`` is moved there first if it lies elsewhere); the other copies
        and ``aux`` (which no solver changes) are left as they are."""
        dev = model.device
        src = other if other.x.device == dev else other.to(dev)
        mask = wp.array(np.asarray(copies, dtype=np.int32), dtype=wp.int32, device=dev)
        for a, b, of in ((self.x, src.x, model.node_copy), (self.v, src.v, model.node_copy),
                         (self.q, src.q, model.frame_copy), (self.w, src.w, model.frame_copy)):
            if a.shape[0]:
                wp.launch(copy_where, dim=a.shape[0], device=dev, inputs=[b, of, mask, a])

    def positions(self) -> np.ndarray:
        return self.x.numpy().astype(np.float64)

    def rotations(self) -> np.ndarray:
        return self.q.numpy().astype(np.float64)


@dataclass
class Control:
    """Per-copy inputs set by a loading protocol: clamp ``displacement`` (vec3, nm) added to the
    clamped nodes' reference positions, ``load_factor`` (-) scaling applied loads, and
    ``activations``: per-copy factors that effects read (name -> array (n_copies,); e.g. the pad's
    ``attraction``, 1 the full law, 0 its repulsive wall only). ``Scene.control()`` makes one with
    every activation its effects declare, at their defaults. ``hold``: a solver's own per-copy
    int32 flags (None: none), set on its internal control: the copies it holds in place, whose
    terms the stencils' forces launches skip. ``running``: a solver's own host mask of the copies
    whose terms the forces launches run at all (None: every copy), with ``term_lists``, each
    stencil's terms of those copies (``Stencil.terms``), which launches recorded in a graph keep
    using: set both with ``run_only`` (in place) or ``for_copies`` (a view sharing the arrays).
    ``assign`` and ``copy`` leave the three out."""

    displacement: wp.array
    load_factor: wp.array
    activations: dict[str, wp.array] = field(default_factory=dict)
    hold: wp.array | None = None
    running: np.ndarray | None = field(default=None, repr=False)
    term_lists: dict = field(default_factory=dict, repr=False)

    def for_copies(self, copies) -> "Control":
        """A control sharing this one's arrays (and ``hold``) whose launches run the terms of
        ``copies`` (a boolean mask per copy) only, or every term (None); this control is unchanged."""
        view = replace(self, running=None, term_lists={})
        view.run_only(copies)
        return view

    def run_only(self, copies) -> None:
        """Forces launches under this control run the terms of ``copies`` (a boolean mask per copy)
        only, or every term (None). The term lists of the last mask are dropped (a graph recorded
        with them must be recorded again)."""
        self.running = None if copies is None else np.array(copies, dtype=bool)
        self.term_lists = {}

    @staticmethod
    def _per_copy(name: str, value, n: int, width: int = 0) -> np.ndarray:
        shape = (n, width) if width else (n,)
        try:
            a = np.broadcast_to(np.asarray(value, dtype=float), shape)
        except ValueError:
            raise ValueError(f"{name} must be one value for all copies or one per copy, shape {shape}; "
                             f"got shape {np.shape(value)}") from None
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite; got {value!r}")
        return a

    def set_displacement(self, u) -> None:
        """u: one vec3 for all copies or an array (n_copies, 3), nm."""
        a = self._per_copy("clamp displacement (nm)", u, self.displacement.shape[0], 3)
        self.displacement.assign(a.astype(self.displacement.numpy().dtype))

    def set_load_factor(self, lam) -> None:
        a = self._per_copy("load factor", lam, self.load_factor.shape[0])
        self.load_factor.assign(a.astype(self.load_factor.numpy().dtype))

    def set_activation(self, name: str, value) -> None:
        """Activation ``name``: one value for all copies or one per copy."""
        if name not in self.activations:
            raise ValueError(f"this Control has no activation {name!r} (it has {sorted(self.activations)}); "
                             "make it with Scene.control()")
        arr = self.activations[name]
        arr.assign(self._per_copy(f"activation {name!r}", value, arr.shape[0]).astype(arr.numpy().dtype))

    def activation(self, name: str) -> np.ndarray:
        """The per-copy values of activation ``name`` (host copy)."""
        if name not in self.activations:
            raise ValueError(f"this Control has no activation {name!r} (it has {sorted(self.activations)})")
        return self.activations[name].numpy().astype(np.float64)

    def assign(self, other: "Control") -> None:
        """Copy the values of ``other`` into this control's arrays (activations it lacks are added)."""
        wp.copy(self.displacement, other.displacement)
        wp.copy(self.load_factor, other.load_factor)
        for k, a in other.activations.items():
            if k in self.activations:
                wp.copy(self.activations[k], a)
            else:
                self.activations[k] = wp.clone(a)

    def copy(self) -> "Control":
        return Control(wp.clone(self.displacement), wp.clone(self.load_factor),
                       {k: wp.clone(a) for k, a in self.activations.items()})

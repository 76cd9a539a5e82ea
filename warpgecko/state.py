"""State (what a solver changes) and Control (what a loading protocol prescribes)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import warp as wp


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
        return State(wp.clone(self.x), wp.clone(self.q), wp.clone(self.v), wp.clone(self.w),
                     {k: wp.clone(a) for k, a in self.aux.items()})

    def assign(self, other: "State") -> None:
        """Copy the values of ``other`` into this state's arrays (same shapes)."""
        for a, b in ((self.x, other.x), (self.q, other.q), (self.v, other.v), (self.w, other.w)):
            wp.copy(a, b)
        for k, a in other.aux.items():
            if k in self.aux:
                wp.copy(self.aux[k], a)
            else:
                self.aux[k] = wp.clone(a)

    def positions(self) -> np.ndarray:
        return self.x.numpy().astype(np.float64)

    def rotations(self) -> np.ndarray:
        return self.q.numpy().astype(np.float64)


@dataclass
class Control:
    """Per-copy inputs set by a loading protocol: clamp ``displacement`` (vec3, nm) added to the
    clamped nodes' reference positions, and ``load_factor`` (-) scaling applied loads."""

    displacement: wp.array
    load_factor: wp.array

    def set_displacement(self, u) -> None:
        """u: one vec3 for all copies or an array (n_copies, 3), nm."""
        n = self.displacement.shape[0]
        a = np.broadcast_to(np.asarray(u, dtype=float), (n, 3))
        if not np.all(np.isfinite(a)):
            raise ValueError(f"clamp displacement must be finite (nm); got {u!r}")
        self.displacement.assign(a.astype(self.displacement.numpy().dtype))

    def set_load_factor(self, lam) -> None:
        n = self.load_factor.shape[0]
        a = np.broadcast_to(np.asarray(lam, dtype=float), (n,))
        if not np.all(np.isfinite(a)):
            raise ValueError(f"load factor must be finite; got {lam!r}")
        self.load_factor.assign(a.astype(self.load_factor.numpy().dtype))

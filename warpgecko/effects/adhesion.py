"""Lennard-Jones pad adhesion to a rigid flat substrate z = 0 (``warpgecko.kernels.adhesion``).

Variants:
* ``paper``: the paper's force (eqs. 18, 20), normal to the substrate, no moment; Newton uses the
  paper's approximate tangent (eqs. 25-29: the derivative at fixed inclination, i.e. the
  position-position block only). Not conservative, so it has no energy.
* ``consistent``: the full variation of the pad's interaction energy, including the moment from
  the dependence on the pad's orientation, with its exact tangent.
"""
from __future__ import annotations

import numpy as np
import warp as wp

from ..kernels.adhesion import adhesion
from ..per_copy import PerCopy
from ..validation import choice, positive
from .base import Effect, Stencil

VARIANTS = ("paper", "consistent")
#: exact: closed-form integral over each element's volume (midpoint width); gauss: n points along S
QUADRATURES = ("exact", "gauss")
#: equilibrium gap of the LJ traction, T(d_eq) = 0: d_eq = 15^(-1/6) r0
D_EQ_FACTOR = 15.0 ** (-1.0 / 6.0)
#: the Control activation scaling the law's attraction per copy (1: the paper's law; 0: its
#: repulsive wall only, for a pad treated as released after a jump-off)
ATTRACTION = "attraction"


def _per_copy(name: str, value, n_copies: int) -> np.ndarray:
    """A positive parameter as one value per copy (given as one value or one per copy)."""
    a = positive(name, value)
    if a.ndim > 1 or a.size not in (1, n_copies):
        raise ValueError(f"{name} must be one value or one per copy ({n_copies},); got shape {a.shape}")
    return np.broadcast_to(a.reshape(-1), (n_copies,)).astype(float)


def gauss_points(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre abscissae on [0, 1] and weights summing to 1."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


class PadAdhesion(Effect):
    """Adhesion of the pad ``edges`` (copy-local indices, ``Model.each_copy``); ``width(S)`` (nm)
    gives the pad width at reference arc length S (or a list of such functions, one per copy),
    ``edge_S`` the (S_i, S_j) of each edge (shape (n, 2), or (n_copies, n, 2) with each copy's
    own); h (nm), A_H (aJ), r0 (nm) and d_c (nm): one value, or one per copy (n_copies,).
    ``self.h``, ``self.A_H``, ``self.r0`` hold the per-copy values. ``quadrature``:
    'exact' (the element's volume integral in closed form, with the width at the element midpoint)
    or 'gauss' (``n_gauss`` points per element, as in the paper). ``edges`` (global) and ``quad_S``
    are ordered copy by copy. The attractive part of the law is scaled per copy by the Control's
    activation ``attraction`` (``ATTRACTION``; 1 by default)."""

    activations = {ATTRACTION: 1.0}

    def __init__(self, model, edges, edge_S, width, h, A_H=0.1, r0=0.4, variant: str = "paper",
                 quadrature: str = "exact", n_gauss: int = 2, d_c=None):
        super().__init__(model)
        self.variant = choice("adhesion variant", variant, VARIANTS)
        self.quadrature = choice("adhesion quadrature", quadrature, QUADRATURES)
        B = model.n_copies
        h = _per_copy("h (pad thickness, nm)", h, B)
        A_H = _per_copy("A_H (Hamaker constant, aJ)", A_H, B)
        r0 = _per_copy("r0 (LJ equilibrium spacing, nm)", r0, B)
        d_c = 0.5 * D_EQ_FACTOR * r0 if d_c is None else _per_copy("d_c (regularisation distance, nm)", d_c, B)
        edges = model.each_copy("edge", edges)
        try:
            S = np.broadcast_to(np.asarray(edge_S, dtype=float), edges.shape + (2,)).reshape(-1, 2)
        except ValueError:
            raise ValueError(f"edge_S (nm) must have shape ({edges.shape[1]}, 2) or {edges.shape + (2,)}; "
                             f"got {np.shape(edge_S)}") from None
        edges = edges.ravel()
        xi, wg = gauss_points(int(n_gauss)) if self.quadrature == "gauss" else (np.array([0.5]), np.array([1.0]))
        Sg = S[:, :1] + xi[None, :] * (S[:, 1:] - S[:, :1])
        widths = list(width) if isinstance(width, (list, tuple)) else [width] * B
        if len(widths) != B or not all(callable(w) for w in widths):
            raise ValueError(f"width must be a function of S (nm) or a list of {B} such functions, one per copy")
        copy = model.host["edge_copy"][edges]
        w_S = np.empty_like(Sg)
        for c, w in enumerate(widths):
            w_S[copy == c] = np.asarray(w(Sg[copy == c]), dtype=float)
        omega = w_S * wg[None, :] * np.abs(S[:, 1:] - S[:, :1])
        positive("pad width w(S) at the quadrature points (nm)", omega)
        self.kernels = adhesion(model.dtype, self.variant == "consistent", self.quadrature == "exact")
        t, dev, n = model.types, model.device, len(edges)
        p = self.kernels.PadParams()
        p.a = wp.array((A_H / (2.0 * np.pi * r0**3))[copy].astype(t.np), dtype=model.dtype, device=dev)
        p.r0 = wp.array(r0[copy].astype(t.np), dtype=model.dtype, device=dev)
        p.d_c = wp.array(d_c[copy].astype(t.np), dtype=model.dtype, device=dev)
        p.copy = wp.array(copy, dtype=wp.int32, device=dev)
        p.h = wp.array(h[copy].astype(t.np), dtype=model.dtype, device=dev)
        p.xi = wp.array(np.broadcast_to(xi, (n, len(xi))).astype(t.np), dtype=model.dtype, device=dev)
        p.omega = wp.array(omega.astype(t.np), dtype=model.dtype, device=dev)
        self.params, self.edges, self.h, self.A_H, self.r0 = p, edges, h, A_H, r0
        self.quad_S = Sg
        # the law pushes the nodes along the substrate normal z; the consistent moment is
        # -dPi/dc d1 x z, in the substrate's plane
        rows = ((0, 2), (1, 2)) + (((2, 0), (2, 1)) if self.variant == "consistent" else ())
        self._stencil = Stencil(model, "edge", self.kernels.pad_adhesion, p, edges, activation=ATTRACTION,
                                columns=None if self.variant == "consistent" else (0, 1), force_rows=rows)
        self._gap = wp.zeros((n, len(xi)), dtype=model.dtype, device=dev)
        self._traction = wp.zeros((n, len(xi)), dtype=model.dtype, device=dev)

    def stencils(self) -> list[Stencil]:
        return [self._stencil]

    def roundoff_floor(self) -> float:
        """The closed-form element integrals divide differences by (dz/d)^2 near the Taylor switch
        (TAYLOR = 1e-3), which amplifies round-off; measured on adhered pads: ~60 eps of the
        element's capacity max|T| x area; estimated as 1e4 eps of it, per copy."""
        from ..gecko.lennard_jones import max_attraction

        area = np.sum(self.params.omega.numpy(), axis=1)
        copy = self.params.copy.numpy()
        out = PerCopy(copy, self.model.n_copies).max(max_attraction(self.A_H, self.r0)[0][copy] * area)
        return 1e4 * float(np.finfo(self.model.types.np).eps) * out

    def energy(self, state, control):
        return super().energy(state, control) if self.variant == "consistent" else None

    def pad_state(self, state, control=None) -> tuple[np.ndarray, np.ndarray]:
        """Lowest bottom-face gap (nm) and normal traction (GPa, > 0 repulsive) per element ('exact')
        or Gauss point, arrays (n_edges, n_points) ordered like ``edges``; ``quad_S`` holds their S.
        The traction uses the control's attraction (default: the full law)."""
        m = self.model
        wp.launch(self.kernels.pad_state, dim=len(self.edges), device=m.device,
                  inputs=[self.params, self._stencil.live(state, control).act, self._stencil.items, m.edge_i,
                          m.edge_j, m.edge_frame, state.x, state.q, self._gap, self._traction])
        return self._gap.numpy().astype(np.float64), self._traction.numpy().astype(np.float64)

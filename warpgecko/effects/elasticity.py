"""Elasticity of the rod network: stretch-shear of every edge, bend-twist of every hinge
(``warpgecko.kernels.rod``), added by one fused launch."""
from __future__ import annotations

import numpy as np
import warp as wp

from ..kernels.rod import rod
from .base import Effect, Stencil, Terms


class Elasticity(Effect):
    """Discrete Simo-Reissner rod energy of the whole model (aJ); forces in nN, torques in aJ."""

    def __init__(self, model):
        super().__init__(model)
        self._rod = rod(model.dtype)
        p = model.rod_params
        self._stencils = [  # f_j = -f_i and tau_b = -tau_a: the tangent computes one of each pair
            Stencil(model, "edge", self._rod.stretch_shear, p, np.arange(model.n_edges), opposite=(0, 1)),
            Stencil(model, "hinge", self._rod.bend_twist, p, np.arange(model.n_hinges), opposite=(0, 1)),
        ]
        # the fused launch's terms: edges, then n_edges + hinges
        self._terms = Terms(np.concatenate([model.host["edge_copy"], model.host["hinge_copy"]]), model.device)

    def stencils(self) -> list[Stencil]:
        return self._stencils

    def apply(self, state, control, f, tau) -> None:
        m = self.model
        terms = self._terms.of(control)
        if terms.shape[0]:
            wp.launch(self._rod.rod_forces, dim=terms.shape[0], device=m.device,
                      inputs=[m.topology, m.rod_params, self._stencils[0].live(state, control), m.n_edges, terms,
                              state.x, state.q, f, tau])

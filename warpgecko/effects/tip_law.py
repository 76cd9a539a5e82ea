"""The spatula tip law as an effect: P(u) at each seta tip with attach/release hysteresis
(``warpgecko.kernels.tip_law``, paper section 6, eqs. 30-31)."""
from __future__ import annotations

import numpy as np
import warp as wp
from numpy.polynomial import Polynomial

from ..kernels.tip_law import N_COEF, tip_law
from ..gecko.tip_law import TipLaw
from .base import Effect, Stencil

PIECES = ("AB", "BC", "DE")
AUX_KEY = "tip_state"


def _coefficients(law: TipLaw):
    """P(x) and W(x) = int_{u0}^{u} P du coefficients of the three pieces (padded to N_COEF)."""
    cP = np.zeros((3, N_COEF))
    cW = np.zeros((3, N_COEF))
    lo, hi = np.zeros(3), np.zeros(3)
    for j, name in enumerate(PIECES):
        l, h = law.domain[name]
        p = Polynomial(law.coef[name])
        u0 = law.u_E if name == "DE" else 0.0
        x0 = (2 * u0 - l - h) / (h - l)
        w = p.integ() * (0.5 * (h - l))
        w = w - w(x0)
        cP[j, : len(p.coef)] = p.coef
        cW[j, : len(w.coef)] = w.coef
        lo[j], hi[j] = l, h
    return cP, cW, lo, hi


class TipLawEffect(Effect):
    """P(u) of ``laws[law_of_tip[t]]`` at the tip ``nodes`` (copy-local indices,
    ``Model.each_copy``; u = z - z_ref, nm). ``law_of_tip`` and ``z_ref`` (nm): one value, one per
    tip, or an (n_copies, n_tips) array with each copy's own. ``self.nodes`` holds the global tips,
    copy by copy. The branch of every tip lives in ``state.aux['tip_state']`` (0 attached,
    1 released); ``update_events`` switches it."""

    def __init__(self, model, nodes, laws: list[TipLaw], law_of_tip=None, z_ref=0.0):
        super().__init__(model)
        local = np.atleast_1d(np.asarray(nodes, dtype=np.int64))
        if local.size == 0:
            raise ValueError("TipLawEffect needs at least one tip node")
        glob = model.each_copy("node", local)
        nodes = glob.ravel()
        laws = list(laws)
        try:
            which = np.broadcast_to(np.asarray(0 if law_of_tip is None else law_of_tip, np.int32), glob.shape).ravel()
            z_ref = np.broadcast_to(np.asarray(z_ref, float), glob.shape).ravel()
        except ValueError:
            raise ValueError(f"law_of_tip and z_ref must be one value, one per tip ({glob.shape[1]},) or one per "
                             f"copy and tip {glob.shape}") from None
        if which.min() < 0 or which.max() >= len(laws):
            raise ValueError(f"law_of_tip must give a law index 0..{len(laws) - 1} for each of the {nodes.size} tips")
        self.nodes, self.laws, self.law_of_tip = nodes, laws, which.copy()
        self.z_ref = z_ref.copy()
        self.kernels = tip_law(model.dtype)
        t, dev = model.types, model.device
        parts = [_coefficients(law) for law in laws]
        p = self.kernels.TipParams()
        p.law = wp.array(which, dtype=wp.int32, device=dev)
        p.z_ref = wp.array(self.z_ref.astype(t.np), dtype=model.dtype, device=dev)
        for name, k in (("cP", 0), ("cW", 1), ("lo", 2), ("hi", 3)):
            setattr(p, name, wp.array(np.array([q[k] for q in parts]).astype(t.np), dtype=model.dtype, device=dev))
        for name in ("u_A", "u_C", "u_D", "u_E"):
            setattr(p, name.replace("_", ""), wp.array(np.array([getattr(law, name) for law in laws]).astype(t.np),
                                                      dtype=model.dtype, device=dev))
        self.params = p
        self._stencil = Stencil(model, "node", self.kernels.tip_force, p, nodes, aux=AUX_KEY,
                                force_rows=((0, 2),))  # the law's force is along z
        self._switched = wp.zeros(1, dtype=wp.int32, device=dev)

    def stencils(self) -> list[Stencil]:
        return [self._stencil]

    def init_state(self, state) -> None:
        state.aux[AUX_KEY] = wp.zeros(self.nodes.size, dtype=wp.int32, device=self.model.device)

    def update_events(self, state) -> int:
        self._switched.zero_()
        wp.launch(self.kernels.tip_events, dim=self.nodes.size, device=self.model.device,
                  inputs=[self.params, state.aux[AUX_KEY], self._stencil.items, state.x, self._switched])
        return int(self._switched.numpy()[0])

    def attached(self, state) -> np.ndarray:
        """Boolean per tip: on the attached branch."""
        return state.aux[AUX_KEY].numpy() == 0

    def tip_forces(self, state) -> np.ndarray:
        """P of every tip (nN, positive pulling the tip towards the substrate) on its current branch:
        their sum is the load the clamp carries."""
        u = state.x.numpy()[self.nodes, 2] - self.z_ref
        released = state.aux[AUX_KEY].numpy() != 0
        P = np.empty(u.size)
        for k, law in enumerate(self.laws):
            on = self.law_of_tip == k
            P[on & ~released] = law.attached(u[on & ~released])[0]
            P[on & released] = law.released(u[on & released])[0]
        return P

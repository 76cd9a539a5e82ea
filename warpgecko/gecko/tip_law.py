"""The spatula's load-displacement law P(u), fitted for use at the seta tips (paper section 6).

Branches (u in nm, P in nN, positive P pulls the tip towards the substrate):

* attached: a degree-4 least-squares polynomial on A-B (u_A <= u <= 0) and a degree-8 one on B-C
  (0 <= u <= u_C); both vanish at B (u = 0, P = 0 by the definition of B), so the law is
  continuous there; continued linearly below A, and held at P(u_C) beyond C until the seta's event
  loop releases the tip;
* released: a degree-8 polynomial on D-E (u_D <= u <= u_E) that vanishes at E, and P = 0 beyond
  E; continued linearly below D (a tip pushed past D re-attaches).

Fits use ``numpy.polynomial.Polynomial.fit`` (least squares on a scaled domain; Demmel 1997).
The law and its derivative are exact polynomials, so P'(u) (eq. 31) is available in closed form.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import Polynomial

DEGREES = {"AB": 4, "BC": 8, "DE": 8}


def _fit_through(u, P, u0, degree):
    """Least-squares polynomial of ``degree`` with P(u0) = 0: P = (u - u0) q(u)."""
    u, P = np.asarray(u, float), np.asarray(P, float)
    keep = np.abs(u - u0) > 1e-9
    lo, hi = float(min(u.min(), u0)), float(max(u.max(), u0))
    x = (2 * u[keep] - lo - hi) / (hi - lo)
    x0 = (2 * u0 - lo - hi) / (hi - lo)
    q = Polynomial.fit(x, P[keep] / (x - x0), degree - 1, domain=[-1, 1], window=[-1, 1])
    p = Polynomial([-x0, 1.0]) * q
    # back to u: P(u) = p((2u - lo - hi)/(hi - lo))
    return p, (lo, hi)


@dataclass
class TipLaw:
    """P(u) of one spatula with its states; coefficients in the scaled variables of each fit."""

    u_A: float
    u_C: float
    u_D: float
    u_E: float
    coef: dict  # branch -> list of coefficients of p(x), x = (2u - lo - hi)/(hi - lo)
    domain: dict  # branch -> (lo, hi), nm
    fit_error_nN: dict = field(default_factory=dict)  # branch -> largest |P_fit - P_data|
    P_max_nN: float = 0.0

    # ------------------------------------------------------------------ fitting
    @staticmethod
    def fit(ab, bc, de, u_A, u_C, u_D, u_E) -> "TipLaw":
        """Fit from (u, P) samples of the three branches (arrays of shape (n, 2))."""
        coef, dom, err = {}, {}, {}
        for name, data, u0 in (("AB", ab, 0.0), ("BC", bc, 0.0), ("DE", de, u_E)):
            data = np.asarray(data, float)
            if len(data) < DEGREES[name] + 1:
                raise ValueError(f"tip-law branch {name} needs at least {DEGREES[name] + 1} samples; got {len(data)}")
            p, (lo, hi) = _fit_through(data[:, 0], data[:, 1], u0, DEGREES[name])
            coef[name], dom[name] = [float(c) for c in p.coef], (lo, hi)
        law = TipLaw(float(u_A), float(u_C), float(u_D), float(u_E), coef, dom)
        for name, data in (("AB", ab), ("BC", bc), ("DE", de)):
            data = np.asarray(data, float)
            err[name] = float(np.abs(law.branch(name, data[:, 0])[0] - data[:, 1]).max())
        law.fit_error_nN = err
        law.P_max_nN = float(np.max(np.asarray(bc)[:, 1]))
        return law

    @staticmethod
    def from_pulloff(result) -> "TipLaw":
        """Fit the branches of a ``warpgecko.gecko.spatula_pulloff.PulloffResult``: A-B and B-C from the pull,
        D-E from the push back."""
        rows, lab = result.rows, result.labels
        missing = [k for k in "ACDE" if k not in lab]
        if missing:
            raise ValueError(f"the pull-off result lacks state(s) {', '.join(missing)} (run the protocol with "
                             "push_back=True through the jump-to-contact D); the tip law needs A, C, D and E")
        pull = [(result.u(r), r.P) for r in rows if r.branch == "A-C"]
        ab = [x for x in pull if x[0] <= 0.0]
        bc = [x for x in pull if x[0] >= 0.0]
        u_D, u_E = result.u(rows[lab["D"]]), result.u(rows[lab["E"]])
        de = [(result.u(r), r.P) for r in rows if r.branch == "E-D" and u_D <= result.u(r) <= u_E]
        return TipLaw.fit(ab, bc, de, result.u(rows[lab["A"]]), result.u(rows[lab["C"]]), u_D, u_E)

    # ------------------------------------------------------------------ evaluation
    def branch(self, name, u):
        """(P, dP/du) of one fitted polynomial at u (nm)."""
        lo, hi = self.domain[name]
        p = Polynomial(self.coef[name])
        x = (2 * np.asarray(u, float) - lo - hi) / (hi - lo)
        return p(x), p.deriv()(x) * 2.0 / (hi - lo)

    def attached(self, u):
        """(P, dP/du) on the attached branch A-B-C: linear below A, P(u_C) beyond C (a tip pulled
        past C holds that force until the seta's event loop releases it)."""
        u = np.asarray(u, float)
        PA, dA = self.branch("AB", self.u_A)
        PC, _ = self.branch("BC", self.u_C)
        ab, dab = self.branch("AB", np.clip(u, self.u_A, 0.0))
        bc, dbc = self.branch("BC", np.clip(u, 0.0, self.u_C))
        P = np.where(u < self.u_A, PA + dA * (u - self.u_A),
                     np.where(u <= 0.0, ab, np.where(u <= self.u_C, bc, PC)))
        dP = np.where(u < self.u_A, dA, np.where(u <= 0.0, dab, np.where(u <= self.u_C, dbc, 0.0)))
        return P, dP

    def released(self, u):
        """(P, dP/du) on the released branch: D-E, zero beyond E, linear below D."""
        u = np.asarray(u, float)
        PD, dD = self.branch("DE", self.u_D)
        de, dde = self.branch("DE", np.clip(u, self.u_D, self.u_E))
        P = np.where(u < self.u_D, PD + dD * (u - self.u_D), np.where(u <= self.u_E, de, 0.0))
        dP = np.where(u < self.u_D, dD, np.where(u <= self.u_E, dde, 0.0))
        return P, dP

    # ------------------------------------------------------------------ storage
    def to_dict(self) -> dict:
        return {"u_A_nm": self.u_A, "u_C_nm": self.u_C, "u_D_nm": self.u_D, "u_E_nm": self.u_E,
                "coef": self.coef, "domain_nm": {k: list(v) for k, v in self.domain.items()},
                "degrees": DEGREES, "fit_error_nN": self.fit_error_nN, "P_max_nN": self.P_max_nN,
                "variable": "x = (2 u - lo - hi)/(hi - lo) on each branch's domain (lo, hi); P in nN, u in nm"}

    @staticmethod
    def from_dict(d: dict) -> "TipLaw":
        return TipLaw(d["u_A_nm"], d["u_C_nm"], d["u_D_nm"], d["u_E_nm"], {k: list(v) for k, v in d["coef"].items()},
                      {k: tuple(v) for k, v in d["domain_nm"].items()}, dict(d.get("fit_error_nN", {})),
                      float(d.get("P_max_nN", 0.0)))

    @staticmethod
    def load(path) -> "TipLaw":
        with open(path) as fh:
            d = json.load(fh)
        return TipLaw.from_dict(d["tip_law"] if "tip_law" in d else d)


def release_bound(law: TipLaw | list[TipLaw]) -> float:
    """The least clamp displacement (nm) at which a structure pulled from above, such as the seta,
    can have let go of every tip that carries ``law`` (or one of the laws of a list): a tip
    releases only once pulled past its law's jump-off u_C, and the clamp has moved at least as far
    as any tip it pulls (the structure's own stretch comes on top)."""
    return float(max(one.u_C for one in tip_laws(law)))


def tip_laws(law: TipLaw | list[TipLaw]) -> list[TipLaw]:
    """``law`` as a list of laws (a single law: a list of one)."""
    return list(law) if isinstance(law, (list, tuple)) else [law]


def draw_tip_laws(entries: list[dict], n_tips: int, seed: int) -> dict:
    """Tips that each carry their own spatula's law: ``n_tips`` draws with replacement
    (``numpy.random.default_rng(seed)``) from ``entries``, the ok rows of a study
    (``tip_laws.json``: {'variant', 'H_sp_nm', 'tip_law'}). Returns the drawn ``laws`` (one per
    distinct variant), ``law_of_tip`` (an index into ``laws`` per tip), ``variant_of_tip`` and
    ``H_sp_nm``, the mean H_sp of the tips' spatulae (nm; the seta stands on it, each tip starting
    at its own state B)."""
    if not entries:
        raise ValueError("the study holds no spatula that finished ok; its tip laws are empty")
    pick = np.random.default_rng(seed).integers(0, len(entries), n_tips)
    distinct, law_of_tip = np.unique(pick, return_inverse=True)
    return {"laws": [TipLaw.from_dict(entries[k]["tip_law"]) for k in distinct],
            "law_of_tip": law_of_tip.astype(np.int32), "variant_of_tip": [int(entries[k]["variant"]) for k in pick],
            "H_sp_nm": float(np.mean([entries[k]["H_sp_nm"] for k in pick]))}

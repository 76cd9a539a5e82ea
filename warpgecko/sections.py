"""Cross-sections and materials of rod edges.

Units: lengths nm, areas nm^2, second moments nm^4, E in GPa (= nN/nm^2).
Frame convention: d3 along the rod axis, d1 and d2 the principal axes of the section; I1 is the
second moment for bending *about* d1, I2 about d2, J the torsion constant; k1, k2 the shear
coefficients for shear along d1, d2 (Cowper 1966).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validation import in_range, positive


@dataclass(frozen=True)
class Material:
    """Linear elastic isotropic material: Young's modulus E (GPa) and Poisson's ratio nu."""

    E: float
    nu: float = 0.2

    def __post_init__(self):
        positive("E (Young's modulus, GPa)", self.E)
        in_range("nu (Poisson's ratio)", self.nu, -1.0, 0.5)

    @property
    def G(self) -> float:
        """Shear modulus E / (2 (1 + nu)), GPa."""
        return self.E / (2.0 * (1.0 + self.nu))


@dataclass(frozen=True)
class Section:
    """Section constants: A (nm^2), I1, I2, J (nm^4), shear coefficients k1, k2 (-)."""

    A: float
    I1: float
    I2: float
    J: float
    k1: float
    k2: float

    def __post_init__(self):
        for name in ("A", "I1", "I2", "J", "k1", "k2"):
            positive(f"section {name}", getattr(self, name))

    @staticmethod
    def circle(d: float, nu: float = 0.2) -> "Section":
        """Solid circle of diameter d (nm); Cowper's k = 6(1+nu)/(7+6nu)."""
        d = float(positive("d (section diameter, nm)", d))
        in_range("nu (Poisson's ratio)", nu, -1.0, 0.5)
        k = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
        I = np.pi * d**4 / 64.0
        return Section(np.pi * d**2 / 4.0, I, I, 2.0 * I, k, k)

    @staticmethod
    def rectangle(h: float, w: float, nu: float = 0.2) -> "Section":
        """Rectangle of thickness h along d1 and width w along d2 (nm): I1 = h w^3/12 (about d1),
        I2 = w h^3/12 (about d2, the stiffness against bending the thin way); Cowper's
        k = 10(1+nu)/(12+11nu); torsion J = beta w h^3 with the series beta(h/w) of a thin strip."""
        h = float(positive("h (section thickness, nm)", h))
        w = float(positive("w (section width, nm)", w))
        in_range("nu (Poisson's ratio)", nu, -1.0, 0.5)
        k = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)
        a, b = max(h, w), min(h, w)
        J = a * b**3 * (1.0 / 3.0 - 0.21 * (b / a) * (1.0 - (b / a) ** 4 / 12.0))
        return Section(h * w, h * w**3 / 12.0, w * h**3 / 12.0, J, k, k)  # I1 about d1, I2 about d2

    @staticmethod
    def blend(s0: "Section", s1: "Section", t: float) -> "Section":
        """Linear interpolation (1 - t) s0 + t s1 of every constant (the paper's transitions)."""
        t = float(in_range("t (blend parameter)", t, 0.0, 1.0, lo_open=False, hi_open=False))
        return Section(*((1 - t) * getattr(s0, n) + t * getattr(s1, n) for n in ("A", "I1", "I2", "J", "k1", "k2")))

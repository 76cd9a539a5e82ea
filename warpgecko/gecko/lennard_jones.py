"""The Lennard-Jones half-space law of the paper, on the host (numpy): eqs. (7), (8), (21).

Units: d, r0 in nm; A_H in aJ (1e-19 J = 0.1 aJ); B in nN/nm^3; T in GPa (nN/nm^2); U in nN/nm.
The device kernels (``warpgecko.kernels.adhesion``) evaluate the same law; the tests compare them.
"""
from __future__ import annotations

import numpy as np

A_H_DEFAULT = 0.1  # aJ, table 3
R0_DEFAULT = 0.4  # nm, table 3


def body_force(d, A_H=A_H_DEFAULT, r0=R0_DEFAULT):
    """B(d) = A_H/(2 pi r0^4) [(r0/d)^10/5 - (r0/d)^4] (eq. 8 with J = 1), > 0 repulsive."""
    rho = r0 / np.asarray(d, dtype=float)
    return A_H / (2 * np.pi * r0**4) * (rho**10 / 5 - rho**4)


def traction(d, A_H=A_H_DEFAULT, r0=R0_DEFAULT, d_c=None):
    """T(d) = A_H/(2 pi r0^3) [(r0/d)^9/45 - (r0/d)^3/3] (eq. 21), with T' = -B. With ``d_c``,
    continued below d_c by its quadratic Taylor polynomial there (the kernels' regularisation)."""
    d = np.asarray(d, dtype=float)
    a = A_H / (2 * np.pi * r0**3)
    if d_c is not None:
        rho_c = r0 / d_c
        Tc = a * (rho_c**9 / 45 - rho_c**3 / 3)
        T1 = a / d_c * (rho_c**3 - rho_c**9 / 5)
        T2 = a / d_c**2 * (2 * rho_c**9 - 4 * rho_c**3)
        e = d - d_c
        return np.where(d < d_c, Tc + T1 * e + 0.5 * T2 * e**2, traction(np.maximum(d, d_c), A_H, r0))
    rho = r0 / d
    return a * (rho**9 / 45 - rho**3 / 3)


def traction_integral(d, A_H=A_H_DEFAULT, r0=R0_DEFAULT):
    """U(d) = A_H/(2 pi r0^2) [(r0/d)^2/6 - (r0/d)^8/360], U' = T, U(inf) = 0."""
    rho = r0 / np.asarray(d, dtype=float)
    return A_H / (2 * np.pi * r0**2) * (rho**2 / 6 - rho**8 / 360)


def equilibrium_gap(r0=R0_DEFAULT):
    """d_eq = 15^(-1/6) r0, where T = 0."""
    return 15.0 ** (-1.0 / 6.0) * r0


def max_attraction(A_H=A_H_DEFAULT, r0=R0_DEFAULT):
    """(|T|_max, d) = (sqrt(5) A_H / (9 pi r0^3), 5^(-1/6) r0): the 'maximum of eqn. (21)'."""
    return np.sqrt(5.0) * A_H / (9.0 * np.pi * r0**3), 5.0 ** (-1.0 / 6.0) * r0

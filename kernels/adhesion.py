"""Lennard-Jones adhesion of a thin pad to a rigid flat substrate (paper eqs. 4-8, 16-21).

Substrate: the plane z = 0 with outward normal n2 = +z. For a material point at distance d from it,
with a = A_H / (2 pi r0^3) (GPa) and rho = r0/d:

    body force (eq. 8)  B(d) = (a/r0) [rho^10/5 - rho^4]                      nN/nm^3, > 0 repulsive
    traction  (eq. 21)  T(d) = a [rho^9/45 - rho^3/3],  T' = -B               GPa
    its integral        U(d) = a r0 [rho^2/6 - rho^8/360],  U' = T            nN/nm

Below d_c the law is continued by the quadratic Taylor polynomial of T at d_c (U by its integral),
so that a state pushed into the substrate has finite forces and no NaN; d_c = d_eq/2 by default,
far inside the repulsive wall (T(d_c) ~ 500 x the attraction maximum).

A pad quadrature point at height r (mid-plane) whose cross-section director d1 makes
c = cos(alpha) = d1 . n2 with the normal has its bottom and top faces at r -/+ h c/2 (eq. 17) and
the interaction energy (reference volume element w dr dS / cos alpha, eq. 16)

    Pi = omega Psi(r, c),  Psi = [U(r + h|c|/2) - U(r - h|c|/2)] / |c|  =  h <T>_[r1, r2],

omega = w(S) x (quadrature weight) in nm^2. Psi is evaluated in closed form, or by its Taylor series
in h c when the faces nearly coincide, so that c -> 0 never divides 0 by 0. The paper's force
(eqs. 18, 20) is  F = -omega dPsi/dr n2 = omega [T(r1) - T(r2)]/c n2  at fixed alpha; the
energy-consistent variant adds the moment tau = -omega dPsi/dc (d1 x n2) from the dependence of Pi
on the orientation. The inclination is taken from the cross-section director d1 (the rotation of
the Simo-Reissner cross-section), the kinematically exact choice for r1, r2.
"""
import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types


@functools.cache
def adhesion(dtype, consistent: bool) -> SimpleNamespace:
    t = types(dtype)
    vec3, quat = t.vec3, t.quat

    @wp.struct
    class PadParams:
        a: wp.array(dtype=dtype)  # A_H / (2 pi r0^3), GPa, per stencil
        r0: wp.array(dtype=dtype)  # nm
        d_c: wp.array(dtype=dtype)  # regularisation distance, nm
        h: wp.array(dtype=dtype)  # pad thickness, nm
        xi: wp.array2d(dtype=dtype)  # quadrature abscissae along the edge, [n, n_gauss]
        omega: wp.array2d(dtype=dtype)  # w(S_g) * weight_g, nm^2, [n, n_gauss]

    @wp.func
    def lj_law(d: dtype, a: dtype, r0: dtype, dc: dtype):
        """(U, T, T', T'', T''', T'''') at distance d (nm), regularised below d_c."""
        e = dtype(0.0)
        dd = d
        if d < dc:
            e = d - dc
            dd = dc
        rho = r0 / dd
        r3 = rho * rho * rho
        r9 = r3 * r3 * r3
        inv = dtype(1.0) / dd
        U = a * r0 * (rho * rho / dtype(6.0) - r9 / rho / dtype(360.0))
        T = a * (r9 / dtype(45.0) - r3 / dtype(3.0))
        T1 = a * inv * (r3 - r9 / dtype(5.0))
        T2 = a * inv * inv * (dtype(2.0) * r9 - dtype(4.0) * r3)
        T3 = a * inv * inv * inv * (dtype(20.0) * r3 - dtype(22.0) * r9)
        T4 = a * inv * inv * inv * inv * (dtype(264.0) * r9 - dtype(120.0) * r3)
        if d < dc:
            U = U + T * e + dtype(0.5) * T1 * e * e + T2 * e * e * e / dtype(6.0)
            T = T + T1 * e + dtype(0.5) * T2 * e * e
            T1 = T1 + T2 * e
            T3 = dtype(0.0)
            T4 = dtype(0.0)
        return U, T, T1, T2, T3, T4

    @wp.func
    def pad_point(r: dtype, c: dtype, h: dtype, a: dtype, r0: dtype, dc: dtype):
        """Psi (nN/nm), dPsi/dr (GPa) and dPsi/dc (nN/nm) of one quadrature point."""
        ca = wp.abs(c)
        sgn = dtype(1.0)
        if c < dtype(0.0):
            sgn = dtype(-1.0)
        delta = dtype(0.5) * h * ca
        psi = dtype(0.0)
        dpsi_dr = dtype(0.0)
        dpsi_dc = dtype(0.0)
        if delta < dtype(1.0e-3) * wp.max(wp.abs(r), r0):
            U, T, T1, T2, T3, T4 = lj_law(r, a, r0, dc)
            d2 = delta * delta
            psi = h * (T + d2 * T2 / dtype(6.0) + d2 * d2 * T4 / dtype(120.0))
            dpsi_dr = h * (T1 + d2 * T3 / dtype(6.0))
            dpsi_dc = h * h * (delta * T2 / dtype(6.0) + d2 * delta * T4 / dtype(60.0))
        else:
            U1, Ta, Tb1, Tb2, Tb3, Tb4 = lj_law(r - delta, a, r0, dc)
            U2, Tc, Td1, Td2, Td3, Td4 = lj_law(r + delta, a, r0, dc)
            psi = (U2 - U1) / ca
            dpsi_dr = (Tc - Ta) / ca
            dpsi_dc = dtype(0.5) * h * (Tc + Ta) / ca - psi / ca
        return psi, dpsi_dr, dpsi_dc * sgn

    @wp.func
    def pad_adhesion(p: PadParams, s: int, xi_: vec3, xj_: vec3, q: quat):
        """Energy (aJ) and forces (nN) / torque (aJ) of the adhesion on one pad edge."""
        n2 = vec3(dtype(0.0), dtype(0.0), dtype(1.0))
        d1 = wp.quat_rotate(q, vec3(dtype(1.0), dtype(0.0), dtype(0.0)))
        c = wp.dot(d1, n2)
        W = dtype(0.0)
        fi = dtype(0.0)
        fj = dtype(0.0)
        dWdc = dtype(0.0)
        for g in range(p.xi.shape[1]):
            x = p.xi[s, g]
            om = p.omega[s, g]
            r = (dtype(1.0) - x) * xi_[2] + x * xj_[2]
            psi, dr, dc = pad_point(r, c, p.h[s], p.a[s], p.r0[s], p.d_c[s])
            W = W + om * psi
            fi = fi - om * (dtype(1.0) - x) * dr
            fj = fj - om * x * dr
            dWdc = dWdc + om * dc
        tau = vec3()
        if wp.static(consistent):
            tau = -dWdc * wp.cross(d1, n2)
        return W, n2 * fi, n2 * fj, tau

    @wp.kernel(enable_backward=False, module=module_name(f"{__name__}.{'consistent' if consistent else 'paper'}", dtype))
    def pad_state(p: PadParams, items: wp.array(dtype=wp.int32), edge_i: wp.array(dtype=wp.int32),
                  edge_j: wp.array(dtype=wp.int32), edge_frame: wp.array(dtype=wp.int32),
                  x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                  gap: wp.array2d(dtype=dtype), traction: wp.array2d(dtype=dtype)):
        """Per quadrature point: the bottom-face gap r1 = r - h|c|/2 (nm) and the traction
        T_c = -|c| dPsi/dr = T(r1) - T(r2) (GPa, > 0 repulsive; eq. 20)."""
        s = wp.tid()
        e = items[s]
        d1 = wp.quat_rotate(q[edge_frame[e]], vec3(dtype(1.0), dtype(0.0), dtype(0.0)))
        c = d1[2]
        for g in range(p.xi.shape[1]):
            xg = p.xi[s, g]
            r = (dtype(1.0) - xg) * x[edge_i[e]][2] + xg * x[edge_j[e]][2]
            psi, dr, dc = pad_point(r, c, p.h[s], p.a[s], p.r0[s], p.d_c[s])
            gap[s, g] = r - dtype(0.5) * p.h[s] * wp.abs(c)
            traction[s, g] = -wp.abs(c) * dr

    return SimpleNamespace(PadParams=PadParams, pad_adhesion=pad_adhesion, pad_point=pad_point, lj_law=lj_law,
                           pad_state=pad_state)

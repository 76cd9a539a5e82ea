"""Lennard-Jones adhesion of a thin pad to a rigid flat substrate (paper eqs. 4-8, 16-21).

Substrate: the plane z = 0 with outward normal n2 = +z. For a material point at distance d from it,
with a = A_H / (2 pi r0^3) (GPa) and rho = r0/d:

    body force (eq. 8)   B(d) = (a/r0) [rho^10/5 - rho^4]        nN/nm^3, > 0 repulsive
    traction (eq. 21)    T(d) = a [rho^9/45 - rho^3/3]           GPa, T' = -B: the energy per volume
    integrals            U(d) = a r0 [rho^2/6 - rho^8/360]       U' = T (nN/nm)
                         V(d) = a r0^2 [rho^7/2520 - rho/6]      V' = U (nN)

A per-element factor scales the attractive part (rho^3 terms) of the law: 1 is the paper's law, 0
leaves only the repulsive wall (a pad that has jumped off is released, see warpgecko.gecko.spatula_pulloff).
Below d_c the law is continued by the Taylor polynomial of T (degree 2) at d_c and its integrals,
so that a state pushed into the substrate has finite forces and no NaN; d_c = d_eq/2 by default,
deep inside the repulsive wall (T(d_c) ~ 500 x the attraction maximum).

A pad element (edge i -> j, a straight segment with a rigid rectangular section h x w; its
cross-section director d1 makes c = cos(alpha) = d1 . n2 with the normal) has its material at
heights z = z_M(S) + zeta c, zeta in [-h/2, h/2] (eq. 17), and the interaction energy (reference
volume element w dr dS / cos(alpha), eq. 16)

    Pi = w h L0 < T(z_M + y) >,   z_M uniform on [z_i, z_j],  y uniform on [-h|c|/2, h|c|/2].

Two quadratures of the integral over S:

* ``exact`` (default): the average is taken in closed form through V (four corner values of the
  element's side profile), with Taylor series where the element is nearly flat or nearly
  vertical, so that c -> 0 or z_i -> z_j never divides 0 by 0. A steep element standing on its
  corner then interacts with the volume it really has near the substrate.
* ``gauss``: n Gauss points along S (the paper uses 2), each with the closed-form thickness average
  h <T>_[r1, r2] = [U(r2) - U(r1)]/c.

The paper's force (eqs. 18, 20) is F = -dPi/dz_M n2 at fixed alpha (no moment); the energy-
consistent variant adds the moment tau = -dPi/dc (d1 x n2) from the dependence on orientation.
"""
import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types
from .stencils import live_type

#: relative size below which a divided difference is replaced by its Taylor series
TAYLOR = 1.0e-3


@functools.cache
def adhesion(dtype, consistent: bool, exact: bool) -> SimpleNamespace:
    t = types(dtype)
    vec3, quat = t.vec3, t.quat
    taylor = dtype(TAYLOR)
    # the law's constant divisors as reciprocals: a product costs a fraction of a division
    c3, c5, c6, c12, c24, c30, c45, c48 = (dtype(1.0 / k) for k in (3, 5, 6, 12, 24, 30, 45, 48))
    c120, c360, c480, c1920, c2520 = (dtype(1.0 / k) for k in (120, 360, 480, 1920, 2520))
    Live = live_type(dtype)

    @wp.struct
    class PadParams:
        a: wp.array(dtype=dtype)  # A_H / (2 pi r0^3), GPa, per stencil
        r0: wp.array(dtype=dtype)  # nm
        d_c: wp.array(dtype=dtype)  # regularisation distance, nm
        copy: wp.array(dtype=wp.int32)  # the copy of each stencil (its attraction: Control, live.act)
        h: wp.array(dtype=dtype)  # pad thickness, nm
        xi: wp.array2d(dtype=dtype)  # gauss: abscissae along the edge, [n, n_q]
        omega: wp.array2d(dtype=dtype)  # gauss: w(S_g) weight_g L0; exact: w(S_mid) L0; nm^2

    @wp.func
    def lj_law(d: dtype, a: dtype, r0: dtype, dc: dtype, lam: dtype):
        """(V, U, T, T', T'', T''', T'''') at distance d (nm), regularised below d_c; ``lam``
        scales the attractive (rho^3) part (1: the full law)."""
        e = dtype(0.0)
        dd = d
        if d < dc:
            e = d - dc
            dd = dc
        inv = dtype(1.0) / dd
        rho = r0 * inv
        rho2 = rho * rho
        rho4 = rho2 * rho2
        r1 = lam * rho
        r3 = r1 * rho2
        r7 = rho4 * rho2 * rho
        r8 = rho4 * rho4
        r9 = r8 * rho
        V = a * r0 * r0 * (r7 * c2520 - r1 * c6)
        U = a * r0 * (r1 * rho * c6 - r8 * c360)
        T = a * (r9 * c45 - r3 * c3)
        T1 = a * inv * (r3 - r9 * c5)
        T2 = a * inv * inv * (dtype(2.0) * r9 - dtype(4.0) * r3)
        T3 = a * inv * inv * inv * (dtype(20.0) * r3 - dtype(22.0) * r9)
        T4 = a * inv * inv * inv * inv * (dtype(264.0) * r9 - dtype(120.0) * r3)
        if d < dc:
            e2 = e * e
            V = V + U * e + dtype(0.5) * T * e2 + T1 * e2 * e * c6 + T2 * e2 * e2 * c24
            U = U + T * e + dtype(0.5) * T1 * e2 + T2 * e2 * e * c6
            T = T + T1 * e + dtype(0.5) * T2 * e2
            T1 = T1 + T2 * e
            T3 = dtype(0.0)
            T4 = dtype(0.0)
        return V, U, T, T1, T2, T3, T4

    @wp.func
    def slab(z: dtype, delta: dtype, a: dtype, r0: dtype, dc: dtype, lam: dtype, scale: dtype):
        """Averages over y in [-delta, delta] at height z: E[U], E[T], E[T'], E[T''], E[T'''],
        E[T''''] and the delta-derivatives of E[U], E[T], E[T'']."""
        B = dtype(0.0)
        A = dtype(0.0)
        A1 = dtype(0.0)
        A2 = dtype(0.0)
        A3 = dtype(0.0)
        A4 = dtype(0.0)
        Bd = dtype(0.0)
        Ad = dtype(0.0)
        A2d = dtype(0.0)
        if delta < taylor * scale:
            V, U, T, T1, T2, T3, T4 = lj_law(z, a, r0, dc, lam)
            d2 = delta * delta
            B = U + d2 * T1 * c6 + d2 * d2 * T3 * c120
            A = T + d2 * T2 * c6 + d2 * d2 * T4 * c120
            A1 = T1 + d2 * T3 * c6
            A2 = T2 + d2 * T4 * c6
            A3 = T3
            A4 = T4
            Bd = delta * T1 * c3 + d2 * delta * T3 * c30
            Ad = delta * T2 * c3 + d2 * delta * T4 * c30
            A2d = delta * T4 * c3
        else:
            Vm, Um, Tm, T1m, T2m, T3m, T4m = lj_law(z - delta, a, r0, dc, lam)
            Vp, Up, Tp, T1p, T2p, T3p, T4p = lj_law(z + delta, a, r0, dc, lam)
            inv = dtype(1.0) / delta
            s = dtype(0.5) * inv
            B = (Vp - Vm) * s
            A = (Up - Um) * s
            A1 = (Tp - Tm) * s
            A2 = (T1p - T1m) * s
            A3 = (T2p - T2m) * s
            A4 = (T3p - T3m) * s
            Bd = (Up + Um) * s - B * inv
            Ad = (Tp + Tm) * s - A * inv
            A2d = (T2p + T2m) * s - A2 * inv
        return B, A, A1, A2, A3, A4, Bd, Ad, A2d

    @wp.func
    def element(zi: dtype, zj: dtype, c: dtype, h: dtype, a: dtype, r0: dtype, dc: dtype, lam: dtype):
        """<T> over the element's side profile (GPa) and its derivatives d/dz_i, d/dz_j (GPa/nm)
        and d/dc (GPa)."""
        ca = wp.abs(c)
        delta = dtype(0.5) * h * ca
        scale = wp.max(wp.min(zi, zj) - delta, dc)
        dz = zj - zi
        DD = dtype(0.0)
        Di = dtype(0.0)
        Dj = dtype(0.0)
        Dd = dtype(0.0)
        if wp.abs(dz) < taylor * scale:
            B, A, A1, A2, A3, A4, Bd, Ad, A2d = slab(dtype(0.5) * (zi + zj), delta, a, r0, dc, lam, scale)
            d2 = dz * dz
            DD = A + A2 * d2 * c24 + A4 * d2 * d2 * c1920
            even = dtype(0.5) * A1 + A3 * d2 * c48
            odd = A2 * dz * c12 + A4 * d2 * dz * c480
            Dj = even + odd
            Di = even - odd
            Dd = Ad + A2d * d2 * c24
        else:
            Bi, Ai, A1i, A2i, A3i, A4i, Bdi, Adi, A2di = slab(zi, delta, a, r0, dc, lam, scale)
            Bj, Aj, A1j, A2j, A3j, A4j, Bdj, Adj, A2dj = slab(zj, delta, a, r0, dc, lam, scale)
            inv = dtype(1.0) / dz
            DD = (Bj - Bi) * inv
            Dj = (Aj - DD) * inv
            Di = (DD - Ai) * inv
            Dd = (Bdj - Bdi) * inv
        sgn = dtype(1.0)
        if c < dtype(0.0):
            sgn = dtype(-1.0)
        return DD, Di, Dj, Dd * dtype(0.5) * h * sgn

    @wp.func
    def pad_point(r: dtype, c: dtype, h: dtype, a: dtype, r0: dtype, dc: dtype, lam: dtype):
        """Gauss point: <T> over the thickness (GPa), its derivatives d/dr (GPa/nm) and d/dc (GPa)."""
        delta = dtype(0.5) * h * wp.abs(c)
        B, A, A1, A2, A3, A4, Bd, Ad, A2d = slab(r, delta, a, r0, dc, lam, wp.max(r - delta, dc))
        sgn = dtype(1.0)
        if c < dtype(0.0):
            sgn = dtype(-1.0)
        return A, A1, Ad * dtype(0.5) * h * sgn

    @wp.func
    def pad_adhesion(p: PadParams, live: Live, s: int, xi_: vec3, xj_: vec3, q: quat):
        """Energy (aJ) and forces (nN) / torque (aJ) of the adhesion on one pad edge; the law's
        attraction scaled by the copy's activation ``live.act`` (the Control's, 1: the full law)."""
        lam = live.act[p.copy[s]]
        n2 = vec3(dtype(0.0), dtype(0.0), dtype(1.0))
        d1 = wp.quat_rotate(q, vec3(dtype(1.0), dtype(0.0), dtype(0.0)))
        c = wp.dot(d1, n2)
        h = p.h[s]
        W = dtype(0.0)
        fi = dtype(0.0)
        fj = dtype(0.0)
        dWdc = dtype(0.0)
        if wp.static(exact):
            m, di, dj, dcc = element(xi_[2], xj_[2], c, h, p.a[s], p.r0[s], p.d_c[s], lam)
            vol = p.omega[s, 0] * h
            W = vol * m
            fi = -vol * di
            fj = -vol * dj
            dWdc = vol * dcc
        else:
            for g in range(p.xi.shape[1]):
                x = p.xi[s, g]
                vol = p.omega[s, g] * h
                m, dr, dcc = pad_point((dtype(1.0) - x) * xi_[2] + x * xj_[2], c, h, p.a[s], p.r0[s], p.d_c[s], lam)
                W = W + vol * m
                fi = fi - vol * (dtype(1.0) - x) * dr
                fj = fj - vol * x * dr
                dWdc = dWdc + vol * dcc
        tau = vec3()
        if wp.static(consistent):
            tau = -dWdc * wp.cross(d1, n2)
        return W, n2 * fi, n2 * fj, tau

    @wp.kernel(enable_backward=False,
               module=module_name(f"{__name__}.{'consistent' if consistent else 'paper'}.{'exact' if exact else 'gauss'}",
                                  dtype))
    def pad_state(p: PadParams, act: wp.array(dtype=dtype), items: wp.array(dtype=wp.int32),
                  edge_i: wp.array(dtype=wp.int32),
                  edge_j: wp.array(dtype=wp.int32), edge_frame: wp.array(dtype=wp.int32),
                  x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                  gap: wp.array2d(dtype=dtype), traction: wp.array2d(dtype=dtype)):
        """Per element (exact) or Gauss point: the lowest bottom-face gap (nm) and the normal
        traction on the pad, force per reference area (GPa, > 0 repulsive; eq. 20), with the copy's
        attraction ``act`` (the Control's activation)."""
        s = wp.tid()
        lam = act[p.copy[s]]
        e = items[s]
        c = wp.quat_rotate(q[edge_frame[e]], vec3(dtype(1.0), dtype(0.0), dtype(0.0)))[2]
        zi = x[edge_i[e]][2]
        zj = x[edge_j[e]][2]
        h = p.h[s]
        if wp.static(exact):
            m, di, dj, dcc = element(zi, zj, c, h, p.a[s], p.r0[s], p.d_c[s], lam)
            gap[s, 0] = wp.min(zi, zj) - dtype(0.5) * h * wp.abs(c)
            traction[s, 0] = -h * (di + dj)
        else:
            for g in range(p.xi.shape[1]):
                xg = p.xi[s, g]
                r = (dtype(1.0) - xg) * zi + xg * zj
                m, dr, dcc = pad_point(r, c, h, p.a[s], p.r0[s], p.d_c[s], lam)
                gap[s, g] = r - dtype(0.5) * h * wp.abs(c)
                traction[s, g] = -h * dr

    return SimpleNamespace(PadParams=PadParams, pad_adhesion=pad_adhesion, element=element, pad_point=pad_point,
                           lj_law=lj_law, pad_state=pad_state)

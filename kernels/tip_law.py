"""The spatula law P(u) at the seta tips (paper eqs. 30-31), one node stencil per tip.

u = z - z_ref (nm): the tip's height above its reference (state B of the spatula, P = 0). The tip
node feels f = -P(u) e_z (nN; P > 0 pulls it towards the substrate) with energy W(u) = int P du
(aJ), so f = -dW/dz; its stiffness P'(u) e_z (x) e_z (eq. 31) is the exact derivative. Each tip is
on one branch (state 0: attached A-B-C, state 1: released D-E); ``tip_events`` switches it after a
converged solve: attached beyond u_C -> released, released below u_D -> attached.

Each branch is a polynomial in x = (2u - lo - hi)/(hi - lo) (coefficients of P and of its integral
W, which the host prepares, 10 per piece: degree <= 8 plus the integral); pieces: 0 = A-B,
1 = B-C, 2 = D-E. Outside the fitted ranges: linear below A and below D; beyond C the force stays
at P(u_C) until the event loop releases the tip (a softening extension would create spurious
equilibria far beyond C); zero beyond E.
"""
import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types
from .stencils import live_type

N_COEF = 10


@functools.cache
def tip_law(dtype) -> SimpleNamespace:
    vec3 = types(dtype).vec3
    Live = live_type(dtype)

    @wp.struct
    class TipParams:
        law: wp.array(dtype=wp.int32)  # per tip: which law
        z_ref: wp.array(dtype=dtype)  # per tip, nm
        cP: wp.array3d(dtype=dtype)  # [law, piece, N_COEF] P(x), nN
        cW: wp.array3d(dtype=dtype)  # [law, piece, N_COEF] W(x), aJ
        lo: wp.array2d(dtype=dtype)  # [law, piece] nm
        hi: wp.array2d(dtype=dtype)
        uA: wp.array(dtype=dtype)  # [law] nm
        uC: wp.array(dtype=dtype)
        uD: wp.array(dtype=dtype)
        uE: wp.array(dtype=dtype)

    @wp.func
    def piece(p: TipParams, k: int, j: int, u: dtype):
        """(P, dP/du, W) of piece j of law k at u (polynomial, no extension)."""
        lo = p.lo[k, j]
        hi = p.hi[k, j]
        g = dtype(2.0) / (hi - lo)
        x = (dtype(2.0) * u - lo - hi) / (hi - lo)
        P = dtype(0.0)
        dP = dtype(0.0)
        W = dtype(0.0)
        for i in range(N_COEF):
            c = N_COEF - 1 - i
            dP = dP * x + P
            P = P * x + p.cP[k, j, c]
            W = W * x + p.cW[k, j, c]
        return P, dP * g, W

    @wp.func
    def extended(p: TipParams, k: int, j: int, u: dtype, u0: dtype):
        """Piece j continued beyond its end u0: P linear, W quadratic."""
        P0, d0, W0 = piece(p, k, j, u0)
        e = u - u0
        return P0 + d0 * e, W0 + P0 * e + dtype(0.5) * d0 * e * e

    @wp.func
    def law_at(p: TipParams, k: int, released: int, u: dtype):
        """(P, W) of law k on its branch at u."""
        P = dtype(0.0)
        W = dtype(0.0)
        if released == 0:
            if u < p.uA[k]:
                P, W = extended(p, k, 0, u, p.uA[k])
            elif u <= dtype(0.0):
                P, dP, W = piece(p, k, 0, u)
            elif u <= p.uC[k]:
                P, dP, W = piece(p, k, 1, u)
            else:  # pulled past C, pending release: the spatula holds P(u_C)
                PC, dC, WC = piece(p, k, 1, p.uC[k])
                P = PC
                W = WC + PC * (u - p.uC[k])
        else:
            if u < p.uD[k]:
                P, W = extended(p, k, 2, u, p.uD[k])
            elif u <= p.uE[k]:
                P, dP, W = piece(p, k, 2, u)
        return P, W

    @wp.func
    def tip_force(p: TipParams, live: Live, s: int, x: vec3):
        """Energy (aJ) and force (nN) of tip s on its branch ``live.aux[s]`` (State.aux: 0 attached,
        1 released)."""
        P, W = law_at(p, p.law[s], live.aux[s], x[2] - p.z_ref[s])
        return W, vec3(dtype(0.0), dtype(0.0), -P)

    @wp.kernel(enable_backward=False, module=module_name(__name__, dtype))
    def tip_events(p: TipParams, branch: wp.array(dtype=wp.int32), items: wp.array(dtype=wp.int32),
                   x: wp.array(dtype=vec3), switched: wp.array(dtype=wp.int32)):
        """Switch each tip's ``branch`` (State.aux: 0 attached, 1 released) at a converged state."""
        s = wp.tid()
        k = p.law[s]
        u = x[items[s]][2] - p.z_ref[s]
        if branch[s] == 0 and u > p.uC[k]:
            branch[s] = 1
            wp.atomic_add(switched, 0, 1)
        elif branch[s] == 1 and u < p.uD[k]:
            branch[s] = 0
            wp.atomic_add(switched, 0, 1)

    return SimpleNamespace(TipParams=TipParams, tip_force=tip_force, tip_events=tip_events, N_COEF=N_COEF)

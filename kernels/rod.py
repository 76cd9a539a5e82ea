"""Discrete Cosserat (Simo-Reissner) rod: stretch-shear per edge, bend-twist per hinge.

Degrees of freedom: node positions x (nm) and frame rotations q. Each edge e joins nodes i -> j and
carries frame f(e); each hinge h joins frames a and b (two edges meeting at a node, a parent and a
child at a branch junction, or a clamp's boundary frame and the first edge).

Energies (aJ) and their gradients come from one definition per stencil, returned together:

* stretch-shear (per edge):
      Gamma = R_f^T (x_j - x_i) / L0,   eps = Gamma - Gamma0,
      W_e   = L0/2 * eps . C_s eps,     C_s = diag(k1 G A, k2 G A, E A)  (nN),
  with n = R_f C_s eps:  f_i = +n,  f_j = -n,  tau_f = (x_j - x_i) x n.
* bend-twist (per hinge, Voronoi length l):
      phi = log(R_a^T R_b)  (rotation vector; the same in frame a and frame b),
      W_h = 1/(2 l) * (phi - phi0) . C_b (phi - phi0),   C_b = diag(E I1, E I2, G J)  (nN nm^2),
  with m = C_b (phi - phi0)/l (local):  tau_b = -R_a J_l(phi)^-T m,  tau_a = -tau_b.

Any reference shape is stress-free because Gamma0 and phi0 are taken from it. Forces are nN,
torques aJ (nN nm), spatial components; f = -dW/dx, tau = -dW/dtheta for spatial spins theta.
"""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types
from .rotations import rotations
from .stencils import live_type
from .topology import Topology


@functools.cache
def rod(dtype) -> SimpleNamespace:
    t = types(dtype)
    vec3, quat = t.vec3, t.quat
    Live = live_type(dtype)  # the stencil's per-launch inputs (unused by the rod's terms)
    rot = rotations(dtype)
    jl_inv_T = rot.jl_inv_T
    rotvec_from_quat = rot.rotvec_from_quat

    @wp.struct
    class RodParams:
        edge_L0: wp.array(dtype=dtype)
        edge_gamma0: wp.array(dtype=vec3)
        edge_Cs: wp.array(dtype=vec3)
        hinge_ell: wp.array(dtype=dtype)
        hinge_phi0: wp.array(dtype=vec3)
        hinge_Cb: wp.array(dtype=vec3)

    @wp.func
    def stretch_shear(p: RodParams, live: Live, e: int, xi: vec3, xj: vec3, q: quat):
        """Energy (aJ) and generalized forces (f_i, f_j in nN, tau in aJ) of edge e."""
        d = xj - xi
        L0 = p.edge_L0[e]
        eps = wp.quat_rotate_inv(q, d) * (dtype(1.0) / L0) - p.edge_gamma0[e]
        nl = wp.cw_mul(p.edge_Cs[e], eps)
        n = wp.quat_rotate(q, nl)
        W = dtype(0.5) * L0 * wp.dot(eps, nl)
        return W, n, -n, wp.cross(d, n)

    @wp.func
    def bend_twist(p: RodParams, live: Live, h: int, qa: quat, qb: quat):
        """Energy (aJ) and torques (tau_a, tau_b in aJ) of hinge h."""
        phi = rotvec_from_quat(wp.quat_inverse(qa) * qb)
        e = phi - p.hinge_phi0[h]
        ml = wp.cw_mul(p.hinge_Cb[h], e) * (dtype(1.0) / p.hinge_ell[h])
        W = dtype(0.5) * wp.dot(e, ml)
        tb = -wp.quat_rotate(qa, jl_inv_T(phi, ml))
        return W, -tb, tb

    @wp.kernel(enable_backward=False, module=module_name(__name__, dtype))
    def rod_forces(
        topo: Topology,
        p: RodParams,
        live: Live,
        n_edges: int,
        terms: wp.array(dtype=wp.int32),
        x: wp.array(dtype=vec3),
        q: wp.array(dtype=quat),
        f: wp.array(dtype=vec3),
        tau: wp.array(dtype=vec3),
    ):
        """Adds stretch-shear (terms < n_edges: edge tid) and bend-twist (the rest: hinge tid -
        n_edges) forces of the ``terms`` (ascending; a thread each); one launch (the terms of copies
        held by a solver, ``live.hold``, skipped)."""
        tid = terms[wp.tid()]
        if tid < n_edges:
            if live.hold[topo.edge_copy[tid]] != 0:
                return
            i = topo.edge_i[tid]
            j = topo.edge_j[tid]
            k = topo.edge_frame[tid]
            W, fi, fj, tk = stretch_shear(p, live, tid, x[i], x[j], q[k])
            wp.atomic_add(f, i, fi)
            wp.atomic_add(f, j, fj)
            wp.atomic_add(tau, k, tk)
        else:
            h = tid - n_edges
            if live.hold[topo.hinge_copy[h]] != 0:
                return
            a = topo.hinge_a[h]
            b = topo.hinge_b[h]
            W, ta, tb = bend_twist(p, live, h, q[a], q[b])
            wp.atomic_add(tau, a, ta)
            wp.atomic_add(tau, b, tb)

    return SimpleNamespace(RodParams=RodParams, stretch_shear=stretch_shear, bend_twist=bend_twist,
                           rod_forces=rod_forces)

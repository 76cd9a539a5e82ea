"""SO(3) helpers on unit quaternions (x, y, z, w), Hamilton product, rotations in radians.

Conventions (used by every kernel of the package):

* A frame's quaternion ``q`` maps material (local) components to spatial ones:
  ``v_spatial = quat_rotate(q, v_local)``.
* Rotational perturbations and torques are *spatial* spins: ``q' = exp(dtheta) q``.
* ``rotvec_from_quat`` is the logarithm (rotation vector, |phi| <= pi),
  ``quat_from_rotvec`` the exponential, ``jl_inv_T`` applies J_l(phi)^-T, the transposed
  inverse of the left Jacobian of SO(3):
  J_l^-1(phi) = I - 1/2 [phi]x + (1/theta^2 - (1 + cos theta)/(2 theta sin theta)) [phi]x^2.
"""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import types


@functools.cache
def rotations(dtype) -> SimpleNamespace:
    t = types(dtype)
    vec3, quat = t.vec3, t.quat
    # the series' constant divisors as reciprocals: a product costs a fraction of a division
    c3, c5, c7, c9, c11, c13, c12, c48, c720, c30240 = (dtype(1.0 / k) for k in (3, 5, 7, 9, 11, 13, 12, 48, 720,
                                                                                  30240))

    @wp.func
    def rotvec_from_quat(q: quat):
        """Rotation vector phi = theta * axis of the unit quaternion q (shortest, theta <= pi)."""
        v = vec3(q[0], q[1], q[2])
        w = q[3]
        if w < dtype(0.0):
            v = -v
            w = -w
        s2 = wp.dot(v, v)
        ratio = dtype(0.0)
        inv_w = dtype(1.0) / w
        x2 = s2 * inv_w * inv_w
        if x2 < dtype(1.0e-2):
            # 2 atan(x)/(w x), x = s/w < 0.1: the series to x^12, truncation x^14/15 < 1e-15
            series = dtype(1.0) - x2 * (c3 - x2 * (c5 - x2 * (c7 - x2 * (c9 - x2 * (c11 - x2 * c13)))))
            ratio = dtype(2.0) * inv_w * series
        else:
            s = wp.sqrt(s2)
            ratio = dtype(2.0) * wp.atan2(s, w) / s
        return v * ratio

    @wp.func
    def quat_from_rotvec(r: vec3):
        """Unit quaternion exp(r) of the rotation vector r (rad)."""
        th2 = wp.dot(r, r)
        s = dtype(0.0)
        c = dtype(0.0)
        if th2 < dtype(1.0e-8):
            s = dtype(0.5) - th2 * c48
            c = dtype(1.0) - th2 * dtype(0.125)
        else:
            th = wp.sqrt(th2)
            s = wp.sin(dtype(0.5) * th) / th
            c = wp.cos(dtype(0.5) * th)
        return quat(r[0] * s, r[1] * s, r[2] * s, c)

    @wp.func
    def retract(dth: vec3, q: quat):
        """First-order retraction normalize((dth/2, 1) * q): the spin dth applied to q.

        Its derivative at dth = 0 equals that of exp(dth) q, so Jacobians taken through it are exact.
        """
        dq = quat(dtype(0.5) * dth[0], dtype(0.5) * dth[1], dtype(0.5) * dth[2], dtype(1.0))
        return wp.normalize(dq * q)

    @wp.func
    def spin(q: quat, omega: vec3, dt: dtype):
        """Advance q by the spatial angular velocity omega over dt (first-order, renormalised)."""
        dq = quat(omega[0], omega[1], omega[2], dtype(0.0)) * q
        return wp.normalize(q + dq * (dtype(0.5) * dt))

    @wp.func
    def jl_inv_T(phi: vec3, m: vec3):
        """J_l(phi)^-T m = m + 1/2 phi x m + c(theta) phi x (phi x m)."""
        th2 = wp.dot(phi, phi)
        c = dtype(0.0)
        if th2 < dtype(1.0e-4):
            c = c12 + th2 * c720 + th2 * th2 * c30240
        else:
            th = wp.sqrt(th2)
            h = dtype(0.5) * th
            c = (dtype(1.0) - h * wp.cos(h) / wp.sin(h)) / th2
        pm = wp.cross(phi, m)
        return m + dtype(0.5) * pm + c * wp.cross(phi, pm)

    return SimpleNamespace(
        rotvec_from_quat=rotvec_from_quat,
        quat_from_rotvec=quat_from_rotvec,
        retract=retract,
        spin=spin,
        jl_inv_T=jl_inv_T,
    )

"""Generic kernels for local stencil terms of an energy.

A *stencil function* returns a local energy W (aJ) together with its negative gradient, the
generalized forces on the stencil's degrees of freedom (nN on nodes, aJ on frames). Three shapes:

* ``edge``:  func(p, s, x_i, x_j, q_f) -> (W, f_i, f_j, tau_f)     items[s] = an edge
* ``hinge``: func(p, s, q_a, q_b)      -> (W, tau_a, tau_b)        items[s] = a hinge
* ``node``:  func(p, s, x_n)           -> (W, f_n)                 items[s] = a node

``p`` is the effect's own ``wp.struct`` of parameter arrays, indexed by the stencil number s.
For each (shape, func, Params) this module builds

* ``forces``: gathers the state, calls func and scatter-adds the forces (atomics);
* ``local``: calls func on the state plus local perturbations d0, d1, d2 (positions added,
  rotations retracted as spatial spins) and writes W and the local forces per stencil, without
  scatter. Its adjoint, seeded with a unit vector on one local force component, returns one row
  of the local Jacobian d(force)/d(perturbation) for every stencil at once; the Newton tangent and
  the Gershgorin bound of the relaxation masses are built from these rows.
"""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types
from .rotations import rotations
from .topology import Topology

#: number of vec3 blocks of local degrees of freedom, and which are frames (else nodes)
SHAPES = {"edge": (False, False, True), "hinge": (True, True), "node": (False,)}


@functools.cache
def stencil_kernels(shape: str, func, params_type, dtype) -> SimpleNamespace:
    t = types(dtype)
    vec3, quat = t.vec3, t.quat
    retract = rotations(dtype).retract
    n_blocks = len(SHAPES.get(shape, ()))
    mod = module_name(f"{__name__}.{shape}.{func.key}", dtype)
    kernel = wp.kernel(enable_backward=False, module=mod)
    differentiable = wp.kernel(enable_backward=True, module=mod)

    if shape == "edge":

        @kernel
        def forces(topo: Topology, p: params_type, items: wp.array(dtype=wp.int32),
                   x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                   f: wp.array(dtype=vec3), tau: wp.array(dtype=vec3)):
            s = wp.tid()
            e = items[s]
            i = topo.edge_i[e]
            j = topo.edge_j[e]
            k = topo.edge_frame[e]
            W, fi, fj, tk = func(p, s, x[i], x[j], q[k])
            wp.atomic_add(f, i, fi)
            wp.atomic_add(f, j, fj)
            wp.atomic_add(tau, k, tk)

        @differentiable
        def local(topo: Topology, p: params_type, items: wp.array(dtype=wp.int32),
                  x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                  d0: wp.array(dtype=vec3), d1: wp.array(dtype=vec3), d2: wp.array(dtype=vec3),
                  W: wp.array(dtype=dtype), g0: wp.array(dtype=vec3), g1: wp.array(dtype=vec3),
                  g2: wp.array(dtype=vec3)):
            s = wp.tid()
            e = items[s]
            w, a, b, c = func(p, s, x[topo.edge_i[e]] + d0[s], x[topo.edge_j[e]] + d1[s],
                              retract(d2[s], q[topo.edge_frame[e]]))
            W[s] = w
            g0[s] = a
            g1[s] = b
            g2[s] = c

        @kernel
        def dofs(topo: Topology, items: wp.array(dtype=wp.int32), out: wp.array2d(dtype=wp.int32)):
            s = wp.tid()
            e = items[s]
            out[s, 0] = topo.edge_i[e]
            out[s, 1] = topo.edge_j[e]
            out[s, 2] = topo.edge_frame[e]

    elif shape == "hinge":

        @kernel
        def forces(topo: Topology, p: params_type, items: wp.array(dtype=wp.int32),
                   x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                   f: wp.array(dtype=vec3), tau: wp.array(dtype=vec3)):
            s = wp.tid()
            h = items[s]
            a = topo.hinge_a[h]
            b = topo.hinge_b[h]
            W, ta, tb = func(p, s, q[a], q[b])
            wp.atomic_add(tau, a, ta)
            wp.atomic_add(tau, b, tb)

        @differentiable
        def local(topo: Topology, p: params_type, items: wp.array(dtype=wp.int32),
                  x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                  d0: wp.array(dtype=vec3), d1: wp.array(dtype=vec3), d2: wp.array(dtype=vec3),
                  W: wp.array(dtype=dtype), g0: wp.array(dtype=vec3), g1: wp.array(dtype=vec3),
                  g2: wp.array(dtype=vec3)):
            s = wp.tid()
            h = items[s]
            w, a, b = func(p, s, retract(d0[s], q[topo.hinge_a[h]]), retract(d1[s], q[topo.hinge_b[h]]))
            W[s] = w
            g0[s] = a
            g1[s] = b

        @kernel
        def dofs(topo: Topology, items: wp.array(dtype=wp.int32), out: wp.array2d(dtype=wp.int32)):
            s = wp.tid()
            h = items[s]
            out[s, 0] = topo.hinge_a[h]
            out[s, 1] = topo.hinge_b[h]

    elif shape == "node":

        @kernel
        def forces(topo: Topology, p: params_type, items: wp.array(dtype=wp.int32),
                   x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                   f: wp.array(dtype=vec3), tau: wp.array(dtype=vec3)):
            s = wp.tid()
            n = items[s]
            W, fn = func(p, s, x[n])
            wp.atomic_add(f, n, fn)

        @differentiable
        def local(topo: Topology, p: params_type, items: wp.array(dtype=wp.int32),
                  x: wp.array(dtype=vec3), q: wp.array(dtype=quat),
                  d0: wp.array(dtype=vec3), d1: wp.array(dtype=vec3), d2: wp.array(dtype=vec3),
                  W: wp.array(dtype=dtype), g0: wp.array(dtype=vec3), g1: wp.array(dtype=vec3),
                  g2: wp.array(dtype=vec3)):
            s = wp.tid()
            w, a = func(p, s, x[items[s]] + d0[s])
            W[s] = w
            g0[s] = a

        @kernel
        def dofs(topo: Topology, items: wp.array(dtype=wp.int32), out: wp.array2d(dtype=wp.int32)):
            s = wp.tid()
            out[s, 0] = items[s]

    else:
        raise ValueError(f"stencil shape must be one of {sorted(SHAPES)}; got {shape!r}")

    @kernel
    def add_row_abs(d0: wp.array(dtype=vec3), d1: wp.array(dtype=vec3), d2: wp.array(dtype=vec3),
                    dof: wp.array2d(dtype=wp.int32), frame_blocks: wp.vec3i, block: int, comp: int,
                    frame_len: wp.array(dtype=dtype),
                    node_rows: wp.array(dtype=vec3), frame_rows: wp.array(dtype=vec3)):
        """Gershgorin bound of one local row r = (block, comp), added to its global DOF:
        sum_j |J_rj| / s_j with s_j = 1 for translations and the frame length l for rotations,
        times l if the row itself is a rotation (rotations measured as l * theta, nm)."""
        s = wp.tid()
        r = dtype(0.0)
        for bl in range(3):
            if bl < n_blocks:
                a = d0[s]
                if bl == 1:
                    a = d1[s]
                if bl == 2:
                    a = d2[s]
                sa = wp.abs(a[0]) + wp.abs(a[1]) + wp.abs(a[2])
                if frame_blocks[bl] != 0:
                    sa = sa / frame_len[dof[s, bl]]
                r = r + sa
        v = vec3()
        if frame_blocks[block] != 0:
            k = dof[s, block]
            v[comp] = r * frame_len[k]
            wp.atomic_add(frame_rows, k, v)
        else:
            v[comp] = r
            wp.atomic_add(node_rows, dof[s, block], v)

    return SimpleNamespace(forces=forces, local=local, dofs=dofs, add_row_abs=add_row_abs,
                           blocks=SHAPES[shape])

"""The relaxation's fictitious masses: 3x3 blocks per node and per frame, scaled to a stability bound.

Central differences at dt = 1 are stable where dt^2 lambda_max(M^-1 K) < 4. Two mass kinds:

* diagonal (Underwood): M_i = c_b k_i I, k_i the DOF's Gershgorin stiffness (the largest absolute
  row sum of its rows of the tangent, ``masses_from_rows``), so that lambda_max <= 1 / c_b;
* blocks (block Jacobi): M_i = c_b rho_i A_i with A_i = |sym K_ii| (the diagonal 3x3 block of the
  tangent with its eigenvalues made positive, floored at ``REL_FLOOR`` of its largest and at the
  copy's floor) and rho_i the block Gershgorin sum of group i's block row,

      rho_i = sum_j || A_i^-1/2 K_ij A_j^-1/2 ||_2     (free groups j).

  M^-1 K is similar to (A^1/2 M^-1 A^1/2) (A^-1/2 K A^-1/2) = c_b^-1 diag(1/rho_i) A^-1/2 K A^-1/2,
  whose block Gershgorin discs (Feingold and Varga 1962) lie within |lambda| <= 1 / c_b: again
  lambda_max(M^-1 K) <= 1 / c_b, with each group's own bound, as Underwood's rows have theirs.
  The blocks take each group's stiff and soft directions apart (a rod node's axial against its
  shear stiffness, a frame's bending against torsion), which a scalar mass cannot.

The masses are taken once a chunk, in spatial axes: a group that turns by theta within a chunk
meets up to (1/REL_FLOOR - 1) sin^2 theta more stiffness along a light direction than its bound
allowed. REL_FLOOR bounds that anisotropy (unbounded, a thin pad's frames made the approach to the
substrate diverge). Where the blocks help and where they do not (large rotations, FIRE, the
approach of some spatulas): docs/benchmarks.md.

``c_b = safety_b / 4``. Each group's mass M_i and its inverse are stored (mat33, nN/nm for nodes,
aJ for frames, per unit dt^2); one thread per group (a node below n_nodes, else a frame), the
group's copy in ``copy`` and whether it is free in ``free``. Only the copies flagged in ``mask``
(int32 per copy) are written.
"""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types

REL_FLOOR = 0.3  # a block's eigenvalues are at least this fraction of its largest


@functools.cache
def masses(dtype) -> SimpleNamespace:
    t = types(dtype)
    vec3, mat33 = t.vec3, t.mat33
    kernel = wp.kernel(enable_backward=False, module=module_name(__name__, dtype))

    @wp.func
    def block(blocks: wp.array(dtype=vec3), k: int):
        """Block k of a BSR vec3 array (row c at 3 k + c)."""
        r0 = blocks[3 * k]
        r1 = blocks[3 * k + 1]
        r2 = blocks[3 * k + 2]
        return mat33(r0[0], r0[1], r0[2], r1[0], r1[1], r1[2], r2[0], r2[1], r2[2])

    @wp.func
    def spectral_norm(a: mat33):
        """||a||_2: the square root of the largest eigenvalue of s = a^T a, in closed form (the
        trigonometric solution of the characteristic cubic, Smith 1961): with m = tr(s)/3 and
        p^2 = |s - m I|_F^2 / 6, lambda_max = m + 2 p cos(acos(det((s - m I)/p) / 2) / 3)."""
        s = wp.transpose(a) * a
        m = wp.trace(s) / dtype(3.0)
        off = s[0, 1] * s[0, 1] + s[0, 2] * s[0, 2] + s[1, 2] * s[1, 2]
        d0 = s[0, 0] - m
        d1 = s[1, 1] - m
        d2 = s[2, 2] - m
        p2 = (d0 * d0 + d1 * d1 + d2 * d2 + dtype(2.0) * off) / dtype(6.0)
        lam = m
        if p2 > dtype(0.0):
            p = wp.sqrt(p2)
            r = wp.clamp(wp.determinant((s - m * wp.identity(3, dtype)) * (dtype(1.0) / p)) * dtype(0.5),
                         dtype(-1.0), dtype(1.0))
            lam = m + dtype(2.0) * p * wp.cos(wp.acos(r) / dtype(3.0))
        return wp.sqrt(wp.max(lam, dtype(0.0)))

    @kernel
    def diagonal(stiff: wp.array(dtype=dtype), scale: wp.array(dtype=dtype), copy: wp.array(dtype=wp.int32),
                 mask: wp.array(dtype=wp.int32), mass: wp.array(dtype=mat33), inv_mass: wp.array(dtype=mat33)):
        """M_i = c_b k_i I (``stiff``: k_i per group, ``scale``: c_b per copy)."""
        i = wp.tid()
        b = copy[i]
        if mask[b] != 0:
            m = scale[b] * stiff[i]
            mass[i] = m * wp.identity(3, dtype)
            inv_mass[i] = (dtype(1.0) / m) * wp.identity(3, dtype)

    @kernel
    def largest(stiff: wp.array(dtype=dtype), copy: wp.array(dtype=wp.int32), mask: wp.array(dtype=wp.int32),
                out: wp.array(dtype=dtype)):
        """Per copy the largest k_i (``out`` zeroed by the caller)."""
        i = wp.tid()
        if mask[copy[i]] != 0:
            wp.atomic_max(out, copy[i], stiff[i])

    @kernel
    def block_roots(blocks: wp.array(dtype=vec3), diag: wp.array(dtype=wp.int32), free: wp.array(dtype=wp.int32),
                    copy: wp.array(dtype=wp.int32), mask: wp.array(dtype=wp.int32), largest: wp.array(dtype=dtype),
                    copy_floor: dtype, tiny: dtype, absolute: wp.array(dtype=mat33), root: wp.array(dtype=mat33)):
        """Per free group i: A_i = |sym K_ii| (``diag``: the slot of block (i, i)), its eigenvalues
        floored at REL_FLOOR of their largest, at ``copy_floor`` x the copy's ``largest`` k_i and at
        ``tiny``, and A_i^-1/2 (``root``)."""
        i = wp.tid()
        b = copy[i]
        if mask[b] == 0 or free[i] == 0:
            return
        k = block(blocks, diag[i])
        q, d = wp.eig3(dtype(0.5) * (k + wp.transpose(k)))
        a = vec3(wp.abs(d[0]), wp.abs(d[1]), wp.abs(d[2]))
        lo = wp.max(wp.max(dtype(REL_FLOOR) * wp.max(a[0], wp.max(a[1], a[2])), copy_floor * largest[b]), tiny)
        a = vec3(wp.max(a[0], lo), wp.max(a[1], lo), wp.max(a[2], lo))
        absolute[i] = q * wp.diag(a) * wp.transpose(q)
        root[i] = q * wp.diag(vec3(dtype(1.0) / wp.sqrt(a[0]), dtype(1.0) / wp.sqrt(a[1]),
                                   dtype(1.0) / wp.sqrt(a[2]))) * wp.transpose(q)

    @kernel
    def block_bound(blocks: wp.array(dtype=vec3), indptr: wp.array(dtype=wp.int32),
                    indices: wp.array(dtype=wp.int32), free: wp.array(dtype=wp.int32),
                    copy: wp.array(dtype=wp.int32), mask: wp.array(dtype=wp.int32), root: wp.array(dtype=mat33),
                    rho: wp.array(dtype=dtype)):
        """Per free group i (a block row): rho_i = sum_j ||A_i^-1/2 K_ij A_j^-1/2||_2 over its free
        columns."""
        i = wp.tid()
        b = copy[i]
        if mask[b] == 0 or free[i] == 0:
            return
        r = dtype(0.0)
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            if free[j] != 0:
                r = r + spectral_norm(root[i] * block(blocks, k) * root[j])
        rho[i] = r

    @kernel
    def block_masses(absolute: wp.array(dtype=mat33), root: wp.array(dtype=mat33), free: wp.array(dtype=wp.int32),
                     copy: wp.array(dtype=wp.int32), mask: wp.array(dtype=wp.int32), scale: wp.array(dtype=dtype),
                     rho: wp.array(dtype=dtype), mass: wp.array(dtype=mat33), inv_mass: wp.array(dtype=mat33)):
        """M_i = c_b rho_i A_i and its inverse (A_i^-1/2 squared; free groups: a fixed group's
        mass stays, unused)."""
        i = wp.tid()
        b = copy[i]
        if mask[b] == 0 or free[i] == 0:
            return
        s = scale[b] * rho[i]
        r = root[i]
        mass[i] = s * absolute[i]
        inv_mass[i] = (dtype(1.0) / s) * (r * r)

    @kernel
    def masses_from_rows(node_rows: wp.array(dtype=vec3), frame_rows: wp.array(dtype=vec3),
                         n_nodes: int, factor: dtype, node_copy: wp.array(dtype=wp.int32),
                         frame_copy: wp.array(dtype=wp.int32), floor_node: wp.array(dtype=dtype),
                         floor_frame: wp.array(dtype=dtype), node_mass: wp.array(dtype=dtype),
                         frame_mass: wp.array(dtype=dtype)):
        """m = factor * max_c rowsum_c (factor = safety dt^2/4), floored to keep m > 0 by the floor
        of the DOF's copy (``floor_node``, ``floor_frame``: per copy)."""
        tid = wp.tid()
        if tid < n_nodes:
            r = node_rows[tid]
            node_mass[tid] = wp.max(factor * wp.max(r[0], wp.max(r[1], r[2])), floor_node[node_copy[tid]])
        else:
            k = tid - n_nodes
            r = frame_rows[k]
            frame_mass[k] = wp.max(factor * wp.max(r[0], wp.max(r[1], r[2])), floor_frame[frame_copy[k]])

    @kernel
    def kinetic_energy(v: wp.array(dtype=vec3), w: wp.array(dtype=vec3), n_nodes: int, mass: wp.array(dtype=mat33),
                       copy: wp.array(dtype=wp.int32), mask: wp.array(dtype=wp.int32), out: wp.array(dtype=dtype)):
        """Per copy flagged in ``mask``: 1/2 sum u.M u over its groups (u: the node's velocity or
        the frame's spin), added into ``out`` (zeroed by the caller)."""
        i = wp.tid()
        b = copy[i]
        if mask[b] != 0:
            u = vec3()
            if i < n_nodes:
                u = v[i]
            else:
                u = w[i - n_nodes]
            wp.atomic_add(out, b, dtype(0.5) * wp.dot(u, mass[i] * u))

    return SimpleNamespace(diagonal=diagonal, largest=largest, masses_from_rows=masses_from_rows,
                           kinetic_energy=kinetic_energy, block_roots=block_roots, block_bound=block_bound,
                           block_masses=block_masses)

"""Newton's placement of a step (``solvers.placement``): a state moved by a (dx, dtheta) per copy.

Frames: q = exp(a dtheta) q0 (spatial spin, ``rotations.quat_from_rotvec``). Nodes: x = x0 + a dx,
or, on a tree held at one clamped node per component, rebuilt edge by edge from the clamp: every
edge's new vector

    d' = exp(a dtheta_f) (d + a (dd - dtheta_f x d)),    d = x0_j - x0_i,  dd = dx_j - dx_i

(f the edge's frame), then x_n = x_p(n) + s_n d'_e(n) for each node n reached from its parent node
p(n) through edge e(n) (s_n = +1 where the edge runs p -> n, else -1), parents first. The tree is
cut into chains (paths whose inner nodes have one child each, ``solvers.linear.tree_chains``); one
thread walks one chain serially and one launch places all chains of a level, over all copies of a
batch: a spatula is one level, a seta one per branching level. The rebuild's arithmetic is the
serial sum's, so the positions do not depend on the batch or the device. Copies not ``moving``
keep (x0, q0) exactly. Lengths nm, rotations rad; ``a`` per copy (dimensionless).
"""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types
from .rotations import rotations


@functools.cache
def placement(dtype) -> SimpleNamespace:
    t = types(dtype)
    vec3, quat = t.vec3, t.quat
    R = rotations(dtype)
    kernel = wp.kernel(enable_backward=False, module=module_name(__name__, dtype))

    @kernel
    def rotate_frames(q0: wp.array(dtype=quat), dth: wp.array(dtype=vec3), a: wp.array(dtype=dtype),
                      moving: wp.array(dtype=wp.int32), frame_copy: wp.array(dtype=wp.int32),
                      q: wp.array(dtype=quat)):
        """q = exp(a dtheta) q0 for the frames of moving copies, q0 for the others."""
        k = wp.tid()
        c = frame_copy[k]
        if moving[c] != 0:
            q[k] = R.quat_from_rotvec(a[c] * dth[k]) * q0[k]
        else:
            q[k] = q0[k]

    @kernel
    def shift_nodes(x0: wp.array(dtype=vec3), dx: wp.array(dtype=vec3), a: wp.array(dtype=dtype),
                    moving: wp.array(dtype=wp.int32), node_copy: wp.array(dtype=wp.int32),
                    x: wp.array(dtype=vec3)):
        """x = x0 + a dx for the nodes of moving copies, x0 for the others."""
        n = wp.tid()
        c = node_copy[n]
        if moving[c] != 0:
            x[n] = x0[n] + a[c] * dx[n]
        else:
            x[n] = x0[n]

    @kernel
    def edge_vectors(x0: wp.array(dtype=vec3), dx: wp.array(dtype=vec3), dth: wp.array(dtype=vec3),
                     a: wp.array(dtype=dtype), edge_i: wp.array(dtype=wp.int32), edge_j: wp.array(dtype=wp.int32),
                     edge_frame: wp.array(dtype=wp.int32), edge_copy: wp.array(dtype=wp.int32),
                     d: wp.array(dtype=vec3)):
        """Every edge's new vector d' (module docstring)."""
        e = wp.tid()
        i = edge_i[e]
        j = edge_j[e]
        s = a[edge_copy[e]]
        th = dth[edge_frame[e]]
        d0 = x0[j] - x0[i]
        d[e] = wp.quat_rotate(R.quat_from_rotvec(s * th), d0 + s * (dx[j] - dx[i] - wp.cross(th, d0)))

    @kernel
    def place(chain_start: wp.array(dtype=wp.int32), members: wp.array(dtype=wp.int32),
              level_chains: wp.array(dtype=wp.int32), first: int, parent: wp.array(dtype=wp.int32),
              edge: wp.array(dtype=wp.int32), sign: wp.array(dtype=dtype), d: wp.array(dtype=vec3),
              x: wp.array(dtype=vec3)):
        """One chain of the level starting at ``first`` in ``level_chains``: x_n = x_p(n) + s_n d_e(n)
        for its nodes ``members[chain_start[c]:chain_start[c + 1]]``, root end first (a root,
        parent -1, keeps its position)."""
        c = level_chains[first + wp.tid()]
        for k in range(chain_start[c], chain_start[c + 1]):
            n = members[k]
            p = parent[n]
            if p >= 0:
                x[n] = x[p] + sign[n] * d[edge[n]]

    @kernel
    def keep_held(x0: wp.array(dtype=vec3), moving: wp.array(dtype=wp.int32), node_copy: wp.array(dtype=wp.int32),
                  x: wp.array(dtype=vec3)):
        """x = x0 at the nodes of the copies not moving."""
        n = wp.tid()
        if moving[node_copy[n]] == 0:
            x[n] = x0[n]

    return SimpleNamespace(rotate_frames=rotate_frames, shift_nodes=shift_nodes, edge_vectors=edge_vectors,
                           place=place, keep_held=keep_held)

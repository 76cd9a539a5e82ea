"""Node positions of a tree of rods rebuilt edge by edge from its clamped roots (``Newton._place``).

Given every edge's new vector d_e (nm), a node n reached from its parent node p(n) through edge
e(n) gets x_n = x_p(n) + s_n d_e(n) (s_n = +1 where the edge runs p -> n, else -1), parents first.
The tree is cut into chains (paths whose inner nodes have one child each, ``solvers.linear.tree_chains``);
one thread walks one chain serially and one launch places all chains of a level, over all copies
of a batch: a spatula is one level, a seta one per branching level. The arithmetic is the serial
sum's, so the positions do not depend on the batch or the device.
"""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types


@functools.cache
def tree_place(dtype) -> SimpleNamespace:
    vec3 = types(dtype).vec3
    kernel = wp.kernel(enable_backward=False, module=module_name(__name__, dtype))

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

    return SimpleNamespace(place=place)

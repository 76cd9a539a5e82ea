"""Prescribed degrees of freedom (clamps): positions X_ref + u(copy) (nm) and rotations q_ref."""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types


@functools.cache
def constraints(dtype) -> SimpleNamespace:
    t = types(dtype)
    vec3, quat = t.vec3, t.quat
    kernel = wp.kernel(enable_backward=False, module=module_name(__name__, dtype))

    @kernel
    def prescribe_nodes(items: wp.array(dtype=wp.int32), X_ref: wp.array(dtype=vec3),
                        copy: wp.array(dtype=wp.int32), u: wp.array(dtype=vec3),
                        x: wp.array(dtype=vec3), v: wp.array(dtype=vec3)):
        s = wp.tid()
        n = items[s]
        x[n] = X_ref[s] + u[copy[s]]
        v[n] = vec3()

    @kernel
    def prescribe_frames(items: wp.array(dtype=wp.int32), q_ref: wp.array(dtype=quat),
                         q: wp.array(dtype=quat), w: wp.array(dtype=vec3)):
        s = wp.tid()
        k = items[s]
        q[k] = q_ref[s]
        w[k] = vec3()

    return SimpleNamespace(prescribe_nodes=prescribe_nodes, prescribe_frames=prescribe_frames)

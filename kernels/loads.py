"""Applied loads: dead point forces (nN) or moments (aJ) scaled by a per-copy load factor, and
viscous drag f = -c v (c in nN per unit pseudo-velocity) for pseudo-dynamics. One factory per
effect, so a scene compiles only the kernels of the effects it lists."""
import functools

import warp as wp

from .precision import module_name, types


@functools.cache
def scaled_load(dtype):
    vec3 = types(dtype).vec3

    @wp.kernel(enable_backward=False, module=module_name(f"{__name__}.scaled", dtype))
    def add_scaled(terms: wp.array(dtype=wp.int32), items: wp.array(dtype=wp.int32), value: wp.array(dtype=vec3),
                   copy: wp.array(dtype=wp.int32), factor: wp.array(dtype=dtype),
                   out: wp.array(dtype=vec3)):
        """out[items[s]] += factor[copy[s]] * value[s]  (forces on nodes or moments on frames), for
        the entries s of ``terms``."""
        s = terms[wp.tid()]
        wp.atomic_add(out, items[s], value[s] * factor[copy[s]])

    return add_scaled


@functools.cache
def drag(dtype):
    vec3 = types(dtype).vec3

    @wp.kernel(enable_backward=False, module=module_name(f"{__name__}.drag", dtype))
    def add_drag(terms: wp.array(dtype=wp.int32), items: wp.array(dtype=wp.int32), coeff: wp.array(dtype=dtype),
                 v: wp.array(dtype=vec3), out: wp.array(dtype=vec3)):
        """out[n] -= c_s v[n]: viscous drag on the nodes n = items[s] of the entries s of ``terms``."""
        s = terms[wp.tid()]
        n = items[s]
        wp.atomic_sub(out, n, v[n] * coeff[s])

    return add_drag

"""Scalar and vector types for one floating-point precision."""

import functools
from types import SimpleNamespace

import warp as wp

SUPPORTED = {"float64": wp.float64, "float32": wp.float32}


def resolve_dtype(dtype) -> type:
    """Return the Warp scalar type for ``dtype`` ('float64', 'float32', wp.float64, wp.float32, numpy dtypes)."""
    if dtype in (wp.float64, wp.float32):
        return dtype
    name = getattr(dtype, "__name__", None) or str(dtype)
    name = {"float": "float64", "double": "float64", "single": "float32"}.get(name, name)
    if name not in SUPPORTED:
        raise ValueError(f"dtype must be one of {sorted(SUPPORTED)}; got {dtype!r}")
    return SUPPORTED[name]


def module_name(base: str, dtype) -> str:
    """Name of the Warp module that holds one factory's kernels for one precision: each factory
    compiles separately, so kernels that no scene uses are never compiled."""
    return f"{base}.{dtype.__name__}"


@functools.cache
def types(dtype) -> SimpleNamespace:
    """``real``, ``vec3``, ``quat``, ``mat33`` and the numpy dtype for one Warp scalar type."""
    return SimpleNamespace(
        real=dtype,
        vec3=wp.types.vector(3, dtype),
        quat=wp.types.quaternion(dtype),
        mat33=wp.types.matrix((3, 3), dtype),
        np=wp.dtype_to_numpy(dtype),
    )

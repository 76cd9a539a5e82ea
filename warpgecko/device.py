"""Device selection: 'cuda' when a GPU is available, else 'cpu'."""
from __future__ import annotations

import re

import numpy as np
import warp as wp


def resolve_device(device=None) -> str:
    """Return a Warp device name. None or 'auto': 'cuda:0' if available, else 'cpu'.
    Accepted: 'cpu', 'cuda', 'cuda:N' (an existing GPU)."""
    wp.init()
    if device is None or device == "auto":
        return "cuda:0" if wp.is_cuda_available() else "cpu"
    name = str(device)
    if name == "cpu":
        return name
    if re.fullmatch(r"cuda(:\d+)?", name):
        if not wp.is_cuda_available():
            raise ValueError(f"device {name!r} requested but no CUDA device is available; use 'cpu'")
        name = name if ":" in name else "cuda:0"
        if int(name.split(":")[1]) >= wp.get_cuda_device_count():
            raise ValueError(f"device {name!r} does not exist; this machine has {wp.get_cuda_device_count()} CUDA device(s)")
        return name
    raise ValueError(f"device must be 'cpu', 'cuda', 'cuda:N' or 'auto'; got {device!r}")



def write_from_host(buf: wp.array, host) -> None:
    """buf <- host (a numpy array with buf's number of scalars; rows of a vector array may come
    flat), in place: on the CPU through a numpy view of buf's own memory (no staging array), on a
    GPU by one host-to-device copy."""
    if buf.device.is_cpu:
        view = buf.numpy()
        view[...] = np.asarray(host).reshape(view.shape)
        return
    buf.assign(host_rows(buf, host))


def host_rows(buf: wp.array, host) -> np.ndarray:
    """``host`` as the numpy array that ``buf.assign`` copies to a GPU: buf's scalar type, one row
    of the element's scalars per element (a flat array for a scalar ``buf``)."""
    scalar = getattr(buf.dtype, "_wp_scalar_type_", buf.dtype)
    rows = np.asarray(host, dtype=wp.dtype_to_numpy(scalar)).reshape(buf.shape[0], -1)
    return rows if rows.shape[1] > 1 else rows[:, 0]

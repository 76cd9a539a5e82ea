"""Device selection: 'cuda' when a GPU is available, else 'cpu'."""
from __future__ import annotations

import re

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

"""Writing results: staged output directories (nothing half-written on failure), JSON and CSV."""
from __future__ import annotations

import csv
import json
import os
import platform
import shutil
import signal
import tempfile
import threading
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path

import numpy as np


@contextmanager
def staged_output(out_dir):
    """Yield a staging folder inside ``out_dir``; its files move into ``out_dir`` only if the block
    succeeds. On any failure the staging folder (and ``out_dir`` if this call created it empty) is
    removed, so a failed run leaves nothing half-written."""
    out = Path(out_dir)
    missing = [p for p in (out, *out.parents) if not p.exists()]  # the folders this call creates
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".staging-", dir=out))
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main else None  # a kill cleans up too
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        for p in missing:
            if p.exists() and not any(p.iterdir()):
                p.rmdir()
        raise
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)
    for f in tmp.iterdir():
        os.replace(f, out / f.name)
    tmp.rmdir()


def _terminate(signum, frame):
    raise SystemExit(128 + signum)


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    return x


def write_json(path, data: dict) -> None:
    with open(path, "w") as fh:
        json.dump(_plain(data), fh, indent=2, sort_keys=False)
        fh.write("\n")


def write_csv(path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(dict.fromkeys(k for r in rows for k in r)))
        w.writeheader()
        for r in rows:
            w.writerow({k: _plain(v) for k, v in r.items()})


def environment(device: str) -> dict:
    """Versions and machine, for results and benchmarks."""
    import warp as wp

    import warpgecko

    env = {"warpgecko": warpgecko.__version__, "warp": wp.config.version, "numpy": np.__version__,
           "python": platform.python_version(), "machine": platform.machine(), "device": device,
           "date": datetime.now(timezone.utc).strftime("%Y-%m-%d")}
    if device.startswith("cuda"):
        env["gpu"] = wp.get_device(device).name
    else:
        env["cpu"] = platform.processor() or platform.machine()
        env["cpu_count"] = os.cpu_count()
    return env

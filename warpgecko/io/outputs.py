"""Writing results: a run's results folder, written whole or not at all, and JSON and CSV.

A results folder is built in a staging folder beside it and moved into place only when the run has
succeeded; a folder that already holds an earlier warpgecko result (it carries the ``MANIFEST``
file) is then replaced as a whole, so a second run into the same folder never leaves stale files
of the first beside its own. A non-empty folder without the manifest is never touched: the run is
refused before it starts (``check_out_dir``).
"""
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

#: the file that marks a folder as a warpgecko results folder (JSON: what wrote it, when, which files)
MANIFEST = ".warpgecko-results.json"


def check_out_dir(out_dir, flag: str = "--out") -> None:
    """ValueError naming ``flag`` unless ``out_dir`` can take a run's results: a folder that does
    not exist yet (under a writable one), an empty folder, or the results folder of an earlier run
    (it will be replaced whole). Refused: a file, a non-empty folder that holds no ``MANIFEST``, and
    anything this user cannot write."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} {out_dir} is a file; name a folder for the results")
    if out.is_dir():
        if any(out.iterdir()) and not (out / MANIFEST).is_file():
            raise ValueError(f"{flag} {out_dir} is a non-empty folder that holds no warpgecko results; name a new "
                             "or empty folder (the folder of an earlier run is replaced whole)")
        if not os.access(out, os.W_OK | os.X_OK):
            raise ValueError(f"{flag} {out_dir}: this folder is not writable")
    parent = next(p for p in out.absolute().parents if p.exists())
    if not parent.is_dir():
        raise ValueError(f"{flag} {out_dir}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{flag} {out_dir}: cannot create or replace it, {parent} is not writable")


class Staging:
    """The staging side of ``staged_output``: ``staging / "name"`` is where a results file is written
    (it lands in the results folder), ``staging.file(path)`` where a file named by its own path is
    (inside the results folder: in the staging folder; elsewhere: a temporary file beside it that
    replaces it with the results)."""

    def __init__(self, folder: Path, out: Path):
        self.folder, self.out = folder, out
        self._outside: dict[Path, Path] = {}

    def __truediv__(self, name) -> Path:
        return self.folder / name

    def __fspath__(self) -> str:
        return str(self.folder)

    def file(self, path) -> Path:
        target = Path(path).absolute()
        out = self.out.absolute()
        if out in target.parents:
            staged = self.folder / target.relative_to(out)
            staged.parent.mkdir(parents=True, exist_ok=True)
            return staged
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.staging-", dir=target.parent)
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())
        self._outside[Path(tmp)] = target
        return Path(tmp)


@contextmanager
def staged_output(out_dir, what: str = "warpgecko"):
    """Yield a ``Staging`` beside ``out_dir``; if the block succeeds its folder becomes ``out_dir``
    (an earlier results folder there is replaced whole; ``what`` is noted in its ``MANIFEST``). On
    any failure or interruption the staging folder, the files staged outside it and the folders
    this call created are removed, so a failed run leaves nothing half-written. Raises ValueError
    (``check_out_dir``) before anything is created if ``out_dir`` cannot take the results."""
    out = Path(out_dir)
    check_out_dir(out, "out_dir")
    missing = [p for p in out.absolute().parents if not p.exists()]  # the folders this call creates
    out.absolute().parent.mkdir(parents=True, exist_ok=True)
    stage = Staging(Path(tempfile.mkdtemp(prefix=f".{out.name}.staging-", dir=out.absolute().parent)), out)
    os.chmod(stage.folder, 0o777 & ~_umask())  # mkdtemp's 0700 is for the staging, not the results
    in_main = threading.current_thread() is threading.main_thread()
    own_handler = in_main and signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    previous = signal.signal(signal.SIGTERM, _terminate) if own_handler else None  # a kill cleans up too
    try:
        yield stage
        files = sorted(str(p.relative_to(stage.folder)) for p in stage.folder.rglob("*") if p.is_file())
        write_json(stage.folder / MANIFEST, {"written_by": what, "files": files,
                                            "date": datetime.now(timezone.utc).isoformat(timespec="seconds")})
    except BaseException:
        shutil.rmtree(stage.folder, ignore_errors=True)
        for tmp in stage._outside:
            tmp.unlink(missing_ok=True)
        for p in missing:
            if p.exists() and not any(p.iterdir()):
                p.rmdir()
        raise
    finally:
        if own_handler:
            signal.signal(signal.SIGTERM, previous)
    old = None
    if out.exists():
        old = out.absolute().parent / f".{out.name}.replaced-{os.getpid()}"
        os.rename(out, old)
    os.rename(stage.folder, out)
    for tmp, target in stage._outside.items():
        os.replace(tmp, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: seconds after which a signal that landed in a finalizer is sent again (``raise_outside_finalizers``)
RESEND_S = 0.05


def raise_outside_finalizers(signum, frame, exc: BaseException) -> None:
    """A signal handler's raise of ``exc`` for the signal ``signum``, which interrupted ``frame``.
    Where that frame runs inside a finalizer (a ``__del__``, e.g. a Warp array's, called whenever an
    array is dropped), Python would print "Exception ignored" and go on without the exception, so
    the run would not stop: there the signal is sent again after RESEND_S instead, to land outside."""
    f = frame
    while f is not None:
        if f.f_code.co_name == "__del__":
            timer = threading.Timer(RESEND_S, os.kill, (os.getpid(), signum))
            timer.daemon = True
            timer.start()
            return
        f = f.f_back
    raise exc


def _terminate(signum, frame):
    raise_outside_finalizers(signum, frame, SystemExit(128 + signum))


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
    """``data`` as JSON at ``path``, written to a temporary file beside it and renamed into place
    (a kill never leaves half a file)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(_plain(data), fh, indent=2, sort_keys=False)
            fh.write("\n")
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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

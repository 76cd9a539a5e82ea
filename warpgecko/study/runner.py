"""Running a study's chunks: here, one after another, or on Dask workers, one chunk (one call of
``spatula_batch.run_batch``) per task. Each finished chunk is written at once (``store``), so an
interruption loses at most the chunks in flight; the table is built from the chunk files, in the
order of the variants, and so is the same whichever way and in whatever order they ran.

Dask (``pip install warpgecko[dask]``): ``dask_local=N`` starts a ``distributed.LocalCluster`` of N
worker processes with one thread each; ``scheduler='dask://HOST:PORT'`` (or ``tcp://``) uses a
running cluster, whose workers should run one task at a time (``dask worker --nthreads 1``;
dask-cuda's ``LocalCUDACluster`` / ``dask cuda worker`` give one worker per GPU, each seeing its GPU
as cuda:0, so ``device='auto'`` puts each worker on its own GPU). The device is resolved on the
worker. The workers need warpgecko importable (installed, or on their PYTHONPATH).
"""
from __future__ import annotations

import importlib.util
import os
import socket
import time

from ..progress import Progress
from . import store
from .spec import StudySpec

DASK_REQUIREMENT = "dask[distributed]"


def check_dask() -> None:
    """RuntimeError saying how to install Dask's distributed scheduler if it is missing."""
    try:
        found = importlib.util.find_spec("distributed") is not None
    except (ImportError, ValueError):  # a broken or blocked install
        found = False
    if not found:
        raise RuntimeError(f"the Dask flags need {DASK_REQUIREMENT}, which is not installed: pip install "
                           f"'warpgecko[dask]' (or pip install '{DASK_REQUIREMENT}')")


def scheduler_address(text: str) -> str:
    """'dask://HOST:PORT' or 'tcp://HOST:PORT' as Dask's address; ValueError otherwise."""
    scheme, sep, rest = text.partition("://")
    host, colon, port = rest.rpartition(":")
    if not sep or scheme not in ("dask", "tcp") or not colon or not host or not port.isdigit():
        raise ValueError(f"--scheduler must be dask://HOST:PORT (or tcp://HOST:PORT); got {text!r}")
    return f"tcp://{host}:{port}"


def run_chunk(params: list[dict], accuracy: str, overrides: dict, device: str, batch_fn: str) -> dict:
    """One chunk: ``batch_fn`` ('module:function', ``spatula_batch.run_batch`` by default) of the
    SpatulaParams fields ``params`` on ``device`` (resolved here, on the machine that runs it); its
    results with the wall time and where it ran."""
    from ..device import resolve_device
    from ..io.cli import start_warp
    from ..gecko.spatula import SpatulaParams
    from .spec import load_batch_fn

    t0 = time.perf_counter()
    start_warp()  # quiet: no banner, no CUDA-driver warning on a machine without a GPU
    dev = resolve_device(device)
    copies = [SpatulaParams(**{**p, "transition": tuple(p.get("transition", SpatulaParams.transition))})
              for p in params]
    results = load_batch_fn(batch_fn)(copies, accuracy, device=dev, progress=False, **overrides)
    return {"results": results, "wall_s": time.perf_counter() - t0, "device": dev, "host": socket.gethostname(),
            "pid": os.getpid()}


def _task(spec: StudySpec, k: int) -> tuple:
    return [spec.params(i).as_dict() for i in spec.chunk(k)], spec.accuracy, spec.overrides


def run_study(spec: StudySpec, out, device: str = "auto", progress: bool = True, dask_local: int | None = None,
              scheduler: str | None = None) -> dict:
    """Compute the chunks of ``spec`` not yet finished in ``out`` (``store.open_study`` made it) and
    write each as it finishes. Returns {'computed': [chunk indices], 'reused': [...], 'wall_s'}.
    A chunk that raised (a bug, a lost worker) is left to a rerun: the others are written first,
    then RuntimeError names it."""
    t0 = time.perf_counter()
    done = store.finished(out, spec)
    todo = [k for k in range(spec.n_chunks) if k not in done]
    bar = Progress("spatula study", {"chunks": spec.n_chunks}, enabled=progress, unit="chunk")
    bar.start("chunks")
    for _ in done:
        bar.tick()
    failed_copies = sum(r["status"] != "ok" for d in done.values() for r in d["results"])
    errors = {}

    def finish(k, data):
        nonlocal failed_copies
        store.write_chunk(out, k, dict(data, chunk=k, variants=list(spec.chunk(k))))
        failed_copies += sum(r["status"] != "ok" for r in data["results"])
        bar.tick(f"chunk {k} in {data['wall_s']:.0f} s on {data['device']}; {failed_copies} failed copies")

    try:
        if dask_local or scheduler:
            errors = _run_dask(spec, todo, device, finish, dask_local, scheduler)
        else:
            for k in todo:
                finish(k, run_chunk(*_task(spec, k), device, spec.batch_fn))
        bar.finish()
    finally:
        bar.close()
    if errors:
        raise RuntimeError("chunk(s) " + ", ".join(f"{k} ({e})" for k, e in sorted(errors.items()))
                           + " raised; the other chunks are written, rerun the same command to compute these")
    return {"computed": [k for k in todo if k not in errors], "reused": sorted(done), "wall_s": time.perf_counter() - t0}


def _run_dask(spec, todo, device, finish, dask_local, scheduler) -> dict:
    """The chunks ``todo`` as Dask tasks; ``finish(k, data)`` for each as it completes. Returns the
    errors of the tasks that raised, by chunk."""
    check_dask()
    from distributed import Client, LocalCluster, as_completed

    cluster = LocalCluster(n_workers=dask_local, threads_per_worker=1, processes=True,
                           dashboard_address=":0") if dask_local else None
    errors = {}
    try:
        try:
            client = Client(cluster if cluster is not None else scheduler_address(scheduler), timeout="20s")
        except (OSError, TimeoutError) as err:
            raise RuntimeError(f"cannot reach the Dask scheduler {scheduler}: {err}") from None
        with client:
            futures = {client.submit(run_chunk, *_task(spec, k), device, spec.batch_fn, pure=False,
                                     key=f"warpgecko-chunk-{k:04d}-{os.getpid()}"): k for k in todo}
            for fut in as_completed(futures):
                k = futures[fut]
                if fut.status == "error":
                    errors[k] = repr(fut.exception())
                else:
                    finish(k, fut.result())
    finally:
        if cluster is not None:
            cluster.close()
    return errors

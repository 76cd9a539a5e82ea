"""A batch of spatula pull-offs: one result per copy, a failed copy reported, never dropped.

INTERIM: the copies run one after another through the single-copy pipeline
(``multiscale.spatula_pulloff``); the batched lockstep protocol (issue 11, items 1-3) replaces this
module with the same entry point and the same keys per copy.

Per copy, ``run_batch`` returns ``spatula_pulloff.summary`` (P_max in nN, displacements and H_sp in
nm, the states A-E; here with the other keys of ``multiscale.spatula_pulloff``'s summary) with ``tip_law`` (``TipLaw.to_dict()`` of the fit to its curve), ``status``
('ok' or 'failed') and ``reason`` ('' when ok, else what failed: a solver that did not converge,
a law that could not be fitted); a failed copy carries only ``status`` and ``reason``.
"""
from __future__ import annotations

import numpy as np

from ..progress import Progress
from ..solvers.result import NotConverged
from .multiscale import spatula_pulloff
from .presets import spatula_settings
from .spatula import SpatulaParams

#: what makes a copy fail (its reason is recorded); anything else is a bug and is raised
COPY_FAILURES = (NotConverged, ValueError, ArithmeticError, np.linalg.LinAlgError)


def run_batch(params: list[SpatulaParams], accuracy: str = "fast", device=None, progress=True,
              **overrides) -> list[dict]:
    """The pull-off of every spatula in ``params`` with the preset ``accuracy`` and ``overrides``
    (``presets.spatula_settings``: mesh, step, route), on ``device``; one dict per copy, in the
    order of ``params`` (see the module docstring). Each copy takes the mesh of the settings
    (``n_pad``, ``n_shaft``), whatever its own. ValueError before any work for bad settings."""
    settings = spatula_settings(accuracy, **overrides)
    copies = [p.with_(n_pad=settings["n_pad"], n_shaft=settings["n_shaft"]) for p in params]
    bar = Progress("spatula batch", {"copies": len(copies)}, enabled=progress, unit="copy")
    bar.start("copies")
    out = []
    try:
        for p in copies:
            out.append(_one(p, settings, device))
            bar.tick(f"{sum(r['status'] == 'failed' for r in out)} failed")
        bar.finish()
    finally:
        bar.close()
    return out


def _one(p: SpatulaParams, settings: dict, device) -> dict:
    try:
        return dict(spatula_pulloff(p, settings, device=device, progress=False).summary, status="ok", reason="")
    except COPY_FAILURES as err:
        return {"status": "failed", "reason": f"{type(err).__name__}: {err}"}

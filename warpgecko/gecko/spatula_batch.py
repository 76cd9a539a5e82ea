"""A batch of spatula pull-offs in lockstep: B copies that differ in their ``SpatulaParams`` (all
but the mesh and the adhesion's discretisation, ``spatula.BATCH_SHARED``) in one scene, one
batched solve per load step.

Each copy runs its own protocol (``spatula_pulloff.CopyProtocol``: its own stage, clamp
displacement, attraction switch, jumps found and bisected on its own), and ``spatula_pulloff.drive``
gathers the copies' requests of a round into one call of the solver route with per-copy
convergence (``copies`` mask; ``Newton`` and ``Relaxation`` solve each copy on its own), so a copy's
results do not depend on the others (on the CPU bit for bit; on a GPU to round-off, since the
relaxation's block reductions sum a copy's DOFs in an order set by its place in the batch:
docs/benchmarks.md), and a copy whose solve fails ends with its reason while the others finish.

Per copy, ``run_batch`` returns the single run's ``spatula_pulloff.summary`` (P_max in nN,
displacements and H_sp in nm, the states A-E) with ``tip_law`` (``TipLaw.to_dict()`` of the fit to
its curve), ``status`` ('ok' or 'failed') and ``reason`` ('' when ok, else what failed: a solver
that did not converge, a law that could not be fitted); a failed copy carries only ``status`` and
``reason``.
"""
from __future__ import annotations

from types import SimpleNamespace

from ..progress import Progress
from ..solvers.route import route_settings, solver_route
from .presets import spatula_settings
from .spatula import SpatulaParams, build_spatula
from .spatula_pulloff import COPY_FAILURES, CopyProtocol, config_for, drive, summary
from .tip_law import TipLaw


def run_batch(params: list[SpatulaParams], accuracy: str = "fast", device=None, progress=True,
              **overrides) -> list[dict]:
    """The pull-off of every spatula in ``params`` in one batch, with the preset ``accuracy`` and
    ``overrides`` (its keys: mesh ``n_pad``, ``n_shaft``, step ``du`` in nm, the route's
    ``solver``, ``method``, ``tol``, ``tangent``, ``newton_first``, ``max_newton_iter``), on
    ``device``; one dict per copy, in the order of ``params`` (module docstring). Each copy takes
    the mesh of the settings, whatever its own. ValueError before any work for bad settings."""
    settings = spatula_settings(accuracy, **overrides)
    if not isinstance(params, (list, tuple)) or not params or not all(isinstance(p, SpatulaParams) for p in params):
        raise ValueError("params must be a non-empty list of SpatulaParams")
    copies = [p.with_(n_pad=settings["n_pad"], n_shaft=settings["n_shaft"]) for p in params]
    sp = build_spatula(copies, device=device)
    route = route_settings(settings)
    solver = solver_route(sp.scene, **route)
    cfg = config_for(settings["du"], route["solver"])
    protocols = [CopyProtocol(cfg, p, h0) for p, h0 in zip(copies, sp.clamp_heights0)]
    B = len(copies)
    bar = Progress("spatula batch", {"rounds": sum(protocols[0]._plan(0.0).values())}, enabled=progress,
                   unit="round")
    bar.start("rounds")
    try:
        outcomes = drive(sp, solver, protocols, cfg=cfg, on_round=lambda n: bar.tick(f"{n} of {B} copies running"))
        bar.finish()
    finally:
        bar.close()
    return [_copy_summary(o, p) for o, p in zip(outcomes, copies)]


def _copy_summary(outcome, p: SpatulaParams) -> dict:
    if isinstance(outcome, Exception):
        return {"status": "failed", "reason": f"{type(outcome).__name__}: {outcome}"}
    try:
        out = summary(outcome, SimpleNamespace(params=p))
        out["tip_law"] = TipLaw.from_pulloff(outcome).to_dict()
    except COPY_FAILURES as err:
        return {"status": "failed", "reason": f"{type(err).__name__}: {err}"}
    return dict(out, status="ok", reason="")


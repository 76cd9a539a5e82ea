"""The multiscale pipeline of the paper (sections 5-6) as library calls: the spatula pull-off, the
tip law P(u) fitted to its curve, and the seta pulled with that law at each of its 256 tips.

    from warpgecko.gecko import multiscale, presets
    from warpgecko.gecko.spatula import SpatulaParams

    sp = multiscale.spatula_pulloff(SpatulaParams(), presets.spatula_preset("default"))
    se = multiscale.seta_pulloff(multiscale.seta_params(sp.summary["H_sp_nm"]), sp.law, presets.seta_preset())

Each call builds its scene, solves the protocol with the route of its settings
(``warpgecko.solvers.route``) and returns a run: the scene, the protocol's result, the fitted law,
and ``summary``, the numbers the paper reports together with the settings that produced them (what
the scenarios write to JSON; ``warpgecko.io.results`` writes runs to disk). Units: nm, nN; the seta's
summary also in um and uN, as its keys say.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from ..solvers.masses import DEFAULT as DEFAULT_MASSES
from ..solvers.newton import Newton
from ..solvers.route import newton_route_settings, route_settings, solver_route
from . import paper
from .seta import SetaParams
from .seta_pulloff import SetaConfig, SetaPulloff, SetaResult, SetaScene, build_seta_scene
from .seta_pulloff import summary as seta_summary
from .spatula import Spatula, SpatulaParams, build_spatula
from .spatula_continuation import SpatulaPath, spatula_path
from .spatula_pulloff import Pulloff, PulloffResult, config_for, newton_check
from .spatula_pulloff import summary as spatula_summary
from .tip_law import TipLaw, release_bound


#: what the summaries' P_max and the CSVs' ``kind`` column mean (written into the JSON beside them)
SPATULA_P_MAX = "the largest P (nN) of the pull from A to the jump-off: CSV rows of branch 'A-C' (all equilibria)"
SPATULA_KINDS = {"equilibrium": "a converged static equilibrium",
                 "jump": "the marker of a jump: a copy of the last stable state before it, not a new equilibrium"}
SETA_P_MAX = ("the largest P (uN) of the equilibria: CSV rows of kind 'equilibrium' (the cascade states, kind "
              "'cascade', left out)")
SETA_KINDS = {"equilibrium": "the step's equilibrium, a point of the pull-off curve",
              "cascade": "an equilibrium with the tips' branches held, after which more tips let go: a state inside "
                         "a release cascade, not a point of the curve"}


@dataclass
class SpatulaRun:
    """A finished spatula pull-off: the scene, the protocol's result, the law fitted to it and the
    summary (``spatula_pulloff.summary`` plus the settings, the tip law and the paper's values), and
    the continuation's path where asked for."""

    spatula: Spatula
    result: PulloffResult
    law: TipLaw
    summary: dict
    path: SpatulaPath | None = None  # the S-shaped path by continuation, if asked for


@dataclass
class SetaRun:
    """A finished seta pull-off: the scene, the protocol's result, the tip law it used and the
    summary (``seta_pulloff.summary`` plus the settings and the paper's values)."""

    seta: SetaScene
    result: SetaResult
    law: TipLaw
    summary: dict

    def picks(self) -> dict[str, int]:
        """Rows worth drawing: A, the first pull equilibrium, and C, the partly released seta at the
        maximum (or the first partly released equilibrium after it)."""
        rows, pull = self.result.rows, self.result.pull_rows()
        i_max = int(np.argmax([r.P for r in pull]))
        n_tips = self.summary["n_tips"]
        c = next((r for r in pull[i_max:] if 0 < r.n_attached < n_tips), pull[i_max])
        return {"A": rows.index(pull[0]), "C": rows.index(c)}


def spatula_pulloff(params: SpatulaParams, settings: dict, device=None, progress: bool = True,
                    check_with_newton: bool = False, continuation: bool = False) -> SpatulaRun:
    """The spatula pull-off (``spatula_pulloff.Pulloff``) with the route and step (``du``, nm) of
    ``settings`` (a preset, ``presets.spatula_preset``, possibly with changes), and the tip law fitted
    to its curve. ``check_with_newton``: recompute every stable equilibrium with Newton (the
    paper's tangent for the paper's adhesion) and add the largest difference in P to the summary.
    ``continuation``: also trace the S-shaped path from C through the unstable branch to D
    (``spatula_continuation``, arc-length steps of ``du``) into ``run.path`` and the summary's
    "continuation". The spatula takes the mesh of ``settings`` (``n_pad``, ``n_shaft``), whatever
    that of ``params``, as ``spatula_batch.run_batch`` does. Raises NotConverged where the protocol
    cannot go on."""
    t0 = time.perf_counter()
    params = params.with_(n_pad=settings["n_pad"], n_shaft=settings["n_shaft"])
    sp = build_spatula(params, device=device)
    route = route_settings(settings)
    result = Pulloff(sp, solver_route(sp.scene, **route), config=config_for(settings["du"], route["solver"]),
                     progress=progress).run()
    wall = time.perf_counter() - t0
    out = spatula_summary(result, sp)
    law = TipLaw.from_pulloff(result)
    out.update({"solver": route["solver"], "relaxation_method": route["method"], "relaxation_masses": route.get("masses", DEFAULT_MASSES),
                "relaxation_tol": route["tol"],
                "newton_tangent": route.get("tangent"),
                **newton_route_settings(route), "device": sp.model.device, "wall_s": wall, "du_nm": settings["du"],
                "accuracy": settings.get("accuracy"), "paper": dict(paper.SPATULA), "tip_law": law.to_dict(),
                "params": params.as_dict(), "P_max_definition": SPATULA_P_MAX, "csv_kind": SPATULA_KINDS})
    if check_with_newton:
        chk = newton_check(result, Newton(sp.scene, max_iter=100))
        rates = chk[np.isfinite(chk[:, 3]), 3]
        dP = np.abs(chk[:, 1] - chk[:, 2])
        exact = chk[:, 4] > 0  # rows next to a fold, recomputed with the exact tangent
        out["newton_check"] = {
            "rows": len(chk), "max_abs_dP_nN": float(dP.max()), "max_abs_dP_at_u_nm": float(chk[np.argmax(dP), 0]),
            "max_rel_dP": float(dP.max() / out["P_max_nN"]),
            # next to a fold the equilibrium is sensitive to the residual the relaxation's tolerance leaves
            "max_rel_dP_off_folds": float(dP[~exact].max(initial=0.0) / out["P_max_nN"]),
            "rows_recomputed_with_exact_tangent": [float(u) for u in chk[exact, 0]],
            "tangent": "effects (the paper's for --adhesion paper)",
            "order_of_convergence_median": float(np.median(rates)) if rates.size else None,
            "solves_showing_an_order": int(rates.size)}
    path = None
    if continuation:
        path = spatula_path(sp, result, ds=settings["du"], progress=progress)
        out["continuation"] = dict(path.summary(), **path.compare(result), protocol_wall_s=wall)
    return SpatulaRun(sp, result, law, out, path)


def seta_params(H_sp: float, soft: bool = False, **kw) -> SetaParams:
    """The seta standing on spatulae of height ``H_sp`` (nm, the spatula's state B), the soft
    variant if ``soft``; ``kw``: other ``SetaParams`` fields (e.g. ``n_per_branch``)."""
    p = SetaParams(H_sp=float(H_sp), **kw)
    return p.soft() if soft else p


def seta_pulloff(params: SetaParams, law: TipLaw | list[TipLaw], settings: dict, device=None, progress: bool = True,
                 source: dict | None = None, law_of_tip=None, check_stability: bool = False) -> SetaRun:
    """The seta pull-off (``seta_pulloff.SetaPulloff``) with the tip law ``law`` at its tips and the
    route, step ``du`` and end ``u_max`` (nm) of ``settings`` (``presets.seta_preset``, possibly with
    changes; its ``soft`` says which of the paper's values to compare with). ``source``: where the
    law came from, added to the summary. A list of laws with ``law_of_tip`` (each tip's index into
    it, ``tip_law.draw_tip_laws``) gives every tip its own law. ``check_stability``: count the negative
    eigenvalues of every recorded equilibrium's tangent (``SetaConfig``). Raises ValueError if ``u_max`` cannot reach the release
    (``release_bound``), NotConverged where the protocol cannot go on."""
    if not settings["u_max"] > release_bound(law):
        raise ValueError(f"u_max = {settings['u_max']:g} nm cannot reach the seta's release: a tip lets go only "
                         f"past the tip law's jump-off u_C = {release_bound(law):.1f} nm; u_max must exceed that")
    t0 = time.perf_counter()
    ss = build_seta_scene(params, law, device=device, law_of_tip=law_of_tip)
    route = route_settings(settings)
    first = settings.get("newton_first_step", 0) if route["solver"] == "newton" else 0
    result = SetaPulloff(ss, solver_route(ss.scene, **route),
                         SetaConfig(du=settings["du"], u_max=settings["u_max"], newton_first_step=first,
                                    check_stability=check_stability),
                         progress=progress).run()
    wall = time.perf_counter() - t0
    out = seta_summary(result, ss)
    soft = bool(settings.get("soft", False))
    out.update({"soft": soft, "solver": route["solver"], "device": ss.model.device, "wall_s": wall,
                "du_nm": settings["du"], "u_max_nm": settings["u_max"],
                **newton_route_settings(route), "newton_first_step": first if route["solver"] == "newton" else None,
                "relaxation_tol": route["tol"], "relaxation_masses": route.get("masses", DEFAULT_MASSES),
                "newton_tangent": route.get("tangent"), **(source or {}),
                "params": asdict(params), "paper": paper.seta(soft), "P_max_definition": SETA_P_MAX,
                "csv_kind": SETA_KINDS, "n_equilibria": len(result.pull_rows()),
                "n_cascade_states": len(result.rows) - len(result.pull_rows())})
    return SetaRun(ss, result, law, out)

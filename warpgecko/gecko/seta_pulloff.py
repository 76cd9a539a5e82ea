"""The seta pull-off (paper section 6, Figs. 8-11): the seta's top is clamped and pulled normal to
the substrate; each of the 256 tips carries the spatula law P(u) with its hysteresis.

At every displacement step the static equilibrium is solved with the tips' branches fixed; then
every tip pulled past C is released onto D-E (and every released tip pushed below D re-attaches)
and the equilibrium is solved again, until no tip switches. A release that overloads its
neighbours thus cascades within the step, each intermediate equilibrium recorded as a 'cascade'
row; the final jump-off is such a cascade, followed by relaxation with its artificial viscosity
(the paper's treatment). P is the clamp's reaction along +z (nN, positive pulling); u the
clamp's displacement (nm).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..effects.clamp import Clamp
from ..effects.elasticity import Elasticity
from ..effects.tip_law import TipLawEffect
from ..progress import Progress
from ..scene import Scene
from .seta import Seta, SetaParams, build_seta
from ..solvers.hybrid import RelaxThenNewton
from ..solvers.result import NotConverged
from ..solvers.stability import negative_eigenvalues
from .tip_law import TipLaw, tip_laws
from ..validation import positive, positive_int


@dataclass
class SetaScene:
    seta: Seta
    scene: Scene
    tips: TipLawEffect
    clamp: Clamp

    @property
    def model(self):
        return self.scene.model


def build_seta_scene(params: SetaParams, law: TipLaw | list[TipLaw], copies: int = 1, dtype="float64", device=None,
                     law_of_tip=None) -> SetaScene:
    """Seta with elasticity, the tip law at its 256 tips (u measured from the reference tips at
    Z = 0, the spatula's state B) and the clamp at the top node and cross-section. ``law``: one law
    for every tip, or a list of laws with ``law_of_tip``, the index of each tip's law
    (``TipLawEffect``)."""
    seta = build_seta(params, copies=copies, dtype=dtype, device=device)
    m = seta.model
    laws = tip_laws(law)
    tips = TipLawEffect(m, seta.local_tips, laws, law_of_tip)
    clamp = Clamp(m, nodes=[seta.local_top], frames=[seta.local_top_frame])
    scale = max(max(abs(one.P_max_nN) for one in laws), 1.0)
    scene = Scene(m, [Elasticity(m), tips], [clamp], force_scale=scale, length_scale=params.H0)
    return SetaScene(seta, scene, tips, clamp)


@dataclass
class SetaRow:
    u: float  # nm
    P: float  # nN
    n_attached: int
    branch: str  # 'pull' (the equilibrium of the step) or 'cascade' (before more tips switched)
    state: object
    iterations: int
    residual: float
    switched: int  # tips that switched after this equilibrium
    # negative eigenvalues of the tangent (``solvers.stability``; 0 stable, -1 singular); None: not checked
    negative_eigenvalues: int | None = None


@dataclass
class SetaConfig:
    du: float = 20.0  # nm
    u_max: float = 10000.0  # nm
    # steps pulled after the last tip let go (P = 0 there): relaxing the free, floppy soft seta is
    # slow (docs/benchmarks.md), so the curve ends at the release by default
    steps_after_release: int = 0
    max_cascade: int = 2000
    # Newton iterations the Newton route tries first at the first solve of every step (0: never):
    # the continuation of the branch the step starts on, from Newton's linear predictor; the solves
    # of a release cascade (after tips switched) go by the route's own setting
    newton_first_step: int = 0
    # count the negative eigenvalues of every recorded equilibrium's tangent (``solvers.stability``)
    check_stability: bool = False

    def __post_init__(self):
        positive("du (nm)", self.du)
        positive("u_max (nm)", self.u_max)
        self.steps_after_release = positive_int("steps_after_release", self.steps_after_release, minimum=0)
        self.newton_first_step = positive_int("newton_first_step", self.newton_first_step, minimum=0)


@dataclass
class SetaResult:
    rows: list[SetaRow]
    wall_s: float

    def pull_rows(self) -> list[SetaRow]:
        return [r for r in self.rows if r.branch == "pull"]


class SetaPulloff:
    """The protocol of the module docstring with ``solver`` (``Relaxation`` or the Newton route
    ``RelaxThenNewton``). A step can have several stable equilibria with the tips' branches held
    (tips near C on the falling part of their attached branch, released tips on D-E). The quasi-static
    one is the continuation of the branch the step starts on, which Newton from its linear predictor
    follows (``SetaConfig.newton_first_step``, tried first at every step's first solve); a flow started
    from the previous state with the clamp moved can swing onto another one, and its Newton
    polish onto a saddle (docs/benchmarks.md). Where Newton does not converge (the branch ends at a
    fold inside the step: a jump) and in a release cascade (a jump: the tips' forces changed) the
    route's own setting decides."""

    def __init__(self, ss: SetaScene, solver, config: SetaConfig | None = None, progress=True):
        self.ss, self.solver, self.cfg = ss, solver, config or SetaConfig()
        if self.cfg.newton_first_step and not isinstance(solver, RelaxThenNewton):
            raise ValueError("SetaConfig.newton_first_step needs the Newton route (RelaxThenNewton); the solver "
                             f"is a {type(solver).__name__}: use newton_first_step=0")
        self.ctl = ss.scene.control()
        self.progress = progress

    def _P(self, state) -> float:
        (R, _), = self.ss.scene.reactions(state, self.ctl)
        return float(R[0, 2])

    def step(self, u: float, state, rows: list[SetaRow]):
        """Equilibrium at u with the event loop; appends the rows, returns the final state."""
        self.ctl.set_displacement((0.0, 0.0, u))
        first = self.cfg.newton_first_step
        for k in range(self.cfg.max_cascade):
            res = self.solver.solve(state, self.ctl, **({"newton_first": first} if first and k == 0 else {}))
            if not res.converged:
                raise NotConverged(f"{res.method} failed at u = {u:.3f} nm: {res.message}")
            state = res.state
            n_att = int(self.ss.tips.attached(state).sum())
            P = self._P(state)
            unstable = int(negative_eigenvalues(self.ss.scene, state, self.ctl)[0]) if self.cfg.check_stability else None
            switched = self.ss.scene.update_events(state)
            rows.append(SetaRow(u, P, n_att, "cascade" if switched else "pull", state.copy() if switched else state,
                                res.iterations, res.max_residual, switched, unstable))
            if switched == 0:
                return state
        raise NotConverged(f"tip releases did not settle within {self.cfg.max_cascade} solves at u = {u:.3f} nm")

    def run(self, state=None) -> SetaResult:
        t0 = time.perf_counter()
        state = self.ss.scene.state() if state is None else state
        rows: list[SetaRow] = []
        # the bar's plan: the steps to u_max, cut to the steps after the release once it comes
        bar = Progress("seta pull-off", {"pull": int(np.ceil(self.cfg.u_max / self.cfg.du)) + 1},
                       enabled=self.progress, unit="step")
        bar.start("pull")
        u, after = 0.0, 0
        try:
            state = self.step(u, state, rows)
            bar.tick()
            while u < self.cfg.u_max and after <= self.cfg.steps_after_release:
                u += self.cfg.du
                state = self.step(u, state, rows)
                last = rows[-1]
                if last.n_attached == 0 and after == 0:
                    bar.start("pull", bar.done["pull"] + 1 + self.cfg.steps_after_release)
                after += last.n_attached == 0
                bar.tick(f"u={u / 1000:7.3f} µm P={last.P / 1000:7.4f} µN attached={last.n_attached}")
            bar.finish()
        finally:
            bar.close()
        if rows[-1].n_attached:
            raise NotConverged(f"{rows[-1].n_attached} tips still attached at u_max = {self.cfg.u_max} nm")
        return SetaResult(rows, time.perf_counter() - t0)


def summary(result: SetaResult, ss: SetaScene) -> dict:
    """The numbers of section 6; the upper bound is the sum of the tips' spatula P_max (256 x P_max
    where every tip carries the same law), ``spatula_P_max_nN`` their mean."""
    pull = result.pull_rows()
    i = int(np.argmax([r.P for r in pull]))
    rep = ss.seta.report
    n_tips = int(ss.seta.tip_nodes.shape[1])
    first_release = next((r.u for r in result.rows if r.n_attached < n_tips or r.switched), None)
    tip_P = ss.tips.tip_forces(pull[i].state)
    tip_P_max = np.array([law.P_max_nN for law in ss.tips.laws])[ss.tips.law_of_tip[:n_tips]]
    return {
        "P_max_uN": pull[i].P * 1e-3,
        "u_at_P_max_um": pull[i].u * 1e-3,
        "n_tips": n_tips,
        "n_attached_at_P_max": pull[i].n_attached,
        "u_first_release_um": None if first_release is None else first_release * 1e-3,
        "u_all_released_um": next(r.u for r in pull if r.n_attached == 0) * 1e-3,
        "upper_bound_uN": float(tip_P_max.sum()) * 1e-3,
        # how the load is shared at P_max: the tips' own forces (nN; negative = pushed into the substrate)
        "tip_P_at_P_max_nN": {"min": float(tip_P.min()), "median": float(np.median(tip_P)),
                              "max": float(tip_P.max()), "sum": float(tip_P.sum())},
        "n_tips_pushed_at_P_max": int((tip_P < 0).sum()),
        "spatula_P_max_nN": float(tip_P_max.mean()),
        "L_se_um": rep["L_se_um"],
        "L_se_3d_um": rep["L_se_3d_um"],
        "L_sh_um": rep["L_sh_um"],
        "n_branches": rep["n_branches"],
        "n_elements": rep["n_elements"],
        "n_rows": len(result.rows),
        "iterations_total": int(sum(r.iterations for r in result.rows)),
        **stability_summary(result),
    }


def stability_summary(result: SetaResult) -> dict:
    """How many recorded equilibria (both kinds) are saddles (a negative eigenvalue of the tangent)
    or singular; None where the run did not check (``SetaConfig.check_stability``)."""
    counts = [r.negative_eigenvalues for r in result.rows]
    checked = all(c is not None for c in counts)
    return {"stability_checked": checked,
            "n_unstable_equilibria": sum(c > 0 for c in counts) if checked else None,
            "n_singular_equilibria": sum(c < 0 for c in counts) if checked else None}


def csv_rows(result: SetaResult) -> list[dict]:
    """One row per solve. ``kind``: 'equilibrium' (the step's equilibrium, a point of the curve) or
    'cascade' (an equilibrium with the tips' branches held, after which more tips switched: a state
    inside a release cascade, not a point of the pull-off curve); ``negative_eigenvalues`` (where
    checked): of its tangent, 0 at a stable equilibrium."""
    return [{"u_um": r.u * 1e-3, "P_uN": r.P * 1e-3, "n_attached": r.n_attached, "branch": r.branch,
             "kind": "equilibrium" if r.branch == "pull" else "cascade",
             "switched": r.switched, "iterations": r.iterations, "residual": r.residual,
             **({} if r.negative_eigenvalues is None else {"negative_eigenvalues": r.negative_eigenvalues})}
            for r in result.rows]

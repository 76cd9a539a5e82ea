"""The spatula's S-shaped equilibrium path around the jump-off, by arc-length continuation
(``solvers.continuation``), from the protocol's state C (``spatula_pulloff``).

The protocol gives the stable branches (each recorded row a converged equilibrium reached by
loading) and C, the last stable state before the jump-off, bisected to ``locate_tol``. The
continuation starts there with the pad's full law throughout: it locates the jump-off fold C to
``fold_tol`` (1e-3 nm), follows the unstable branch back to the fold D where the path turns up
onto the push-back branch (the jump-to-contact fold, located alike) and follows that branch until
u passes u_C again. On a pad mesh much coarser than the peel zone the pull branch itself is a chain
of stable pieces joined by element-sized front jumps (each a small fold pair): the continuation
does not walk the pull branch, and the unstable branch keeps such small folds next to C.

u = z - z_B (nm, from state B), P the clamp's reaction along +z (nN), as in the protocol. Along the
path the clamp does the work W(s) = int P du (aJ): between two equilibria joined by the path, the
change of the spatula's potential energy where its forces have one (the paper's adhesion law has
none, ``effects.adhesion``; then W is the clamp's work along the path of equilibria). For
u_D <= u <= u_C, with W_r(u) on the released (push-back) branch, W_x(u) the lowest W of the unstable
part of the path at u, and the pull branch's energy taken from the protocol's rows,
Pi_p(u) = W(C) - int_u^{u_C} P_pull du (trapezoid; on a coarse pad this leaves out what its front
jumps dissipate):

    barrier of the jump-to-contact  W_x(u) - W_r(u)   (0 at u_D)
    barrier of the jump-off         W_x(u) - Pi_p(u)  (0 at u_C)
    hysteresis (the clamp's work over one pull-push cycle between u_D and u_C, what the two jumps
    dissipate)                      int_{u_D}^{u_C} P_pull du - int_{u_D}^{u_C} P_r du.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..progress import Progress
from ..protocol import displacement_setter
from ..solvers.continuation import Continuation, ContinuationResult
from ..solvers.result import NotConverged
from .spatula_pulloff import Pulloff, PulloffResult

#: the columns of the path, per point, and what each holds (written beside the CSV into the JSON)
PATH_COLUMN_UNITS = {
    "u_nm": "clamp displacement from state B, nm", "P_nN": "clamp reaction along +z, nN",
    "s_nm": "arc length of the path from C (RMS displacement of the free DOFs and u), nm",
    "du_ds": "the unit tangent's u component (changes sign at a fold)",
    "segment": "folds passed since C's side of the path (0: the pull branch at C)",
    "unstable_modes": "eigenvalues of the tangent with a negative real part found at the segment's middle point",
    "stable": "no unstable mode found and det K_ff > 0", "det_sign": "sign of det K_ff",
    "adhered_nm": "pad length closer than contact_gap to the substrate, nm", "min_gap_nm": "smallest pad gap, nm",
    "iterations": "corrector iterations", "work_aJ": "the clamp's work int P du along the path from C, aJ"}
COLUMNS = tuple(PATH_COLUMN_UNITS)


@dataclass
class SpatulaPath:
    """The continuation's path as ``columns`` (arrays over its points in order of arc length, names
    ``COLUMNS``); ``fold_C``, ``fold_D`` (dicts: u_nm, P_nN, point, bracket_u_nm, eigenvalue);
    ``pull`` the protocol's pull branch (u_nm, P_nN rows of 'A-C'); the raw ``result``; ``wall_s``."""

    columns: dict
    fold_C: dict
    fold_D: dict
    pull: np.ndarray
    result: ContinuationResult
    z_B: float
    fold_tol: float
    wall_s: float

    def _pieces(self, first: int, last: int):
        """(u, W) of each segment first..last, in order of u (each segment is monotone in u)."""
        c = self.columns
        out = []
        for k in range(first, last + 1):
            on = c["segment"] == k
            order = np.argsort(c["u_nm"][on])
            out.append((c["u_nm"][on][order], c["work_aJ"][on][order]))
        return out

    def released(self):
        """(u, P, W) of the branch after the fold D, in order of u."""
        c, on = self.columns, self.columns["segment"] == self.columns["segment"].max()
        order = np.argsort(c["u_nm"][on])
        return c["u_nm"][on][order], c["P_nN"][on][order], c["work_aJ"][on][order]

    def _pull_work(self, u) -> np.ndarray:
        """int_u^{u_C} P_pull du (aJ) on the protocol's pull rows (trapezoid), u_C the fold's."""
        uu, PP = self.pull[:, 0], self.pull[:, 1]
        grid = np.union1d(uu[uu < self.fold_C["u_nm"]], [self.fold_C["u_nm"]])
        P = np.interp(grid, uu, PP)
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(grid))])
        return cum[-1] - np.interp(u, grid, cum)

    def barriers(self, n: int = 201) -> dict:
        """u (nm) over [u_D, u_C] and the barriers (aJ) of the jump-off and the jump-to-contact there."""
        c = self.columns
        u = np.linspace(self.fold_D["u_nm"], self.fold_C["u_nm"], n)
        last = int(c["segment"].max())
        W_x = np.full(n, np.inf)
        tol = 2.0 * self.fold_tol
        for uu, WW in self._pieces(1, last - 1):  # the unstable part: from fold C to fold D
            inside = (u >= uu[0] - tol) & (u <= uu[-1] + tol)  # a piece ends within fold_tol of its folds
            W_x[inside] = np.minimum(W_x[inside], np.interp(u[inside], uu, WW))
        ur, _, Wr = self.released()
        W_C = c["work_aJ"][self.fold_C["point"]]
        return {"u_nm": u, "jump_to_contact_aJ": W_x - np.interp(u, ur, Wr),
                "jump_off_aJ": W_x - (W_C - self._pull_work(u))}

    def hysteresis_aJ(self) -> float:
        """int_{u_D}^{u_C} (P_pull - P_released) du (aJ)."""
        ur, _, Wr = self.released()
        uC, uD = self.fold_C["u_nm"], self.fold_D["u_nm"]
        return float(self._pull_work(uD) - (np.interp(uC, ur, Wr) - np.interp(uD, ur, Wr)))

    def summary(self) -> dict:
        b = self.barriers()
        r = self.result
        return {"u_C_nm": self.fold_C["u_nm"], "P_C_nN": self.fold_C["P_nN"], "u_D_nm": self.fold_D["u_nm"],
                "P_D_nN": self.fold_D["P_nN"], "fold_C": self.fold_C, "fold_D": self.fold_D,
                "hysteresis_aJ": self.hysteresis_aJ(),
                "max_jump_off_barrier_aJ": float(np.max(b["jump_off_aJ"])),
                "max_jump_to_contact_barrier_aJ": float(np.max(b["jump_to_contact_aJ"])),
                "n_points": len(self.columns["u_nm"]),
                "folds": [{"kind": f.kind, "u_nm": f.u - self.z_B, "bracket_u_nm": f.bracket_u,
                           "refinements": f.refinements, "eigenvalue": f.eigenvalue} for f in r.folds],
                "bifurcations_at_points": r.bifurcations,
                "unstable_modes_per_segment": {str(k): v for k, v in r.segment_index.items()},
                "corrector_iterations_total": int(self.columns["iterations"].sum()), "wall_s": self.wall_s}

    def compare(self, result: PulloffResult) -> dict:
        """The protocol's C and D (``result``, bisected by its relaxation or Newton route) beside the
        folds, and the clamp's work over the protocol's recorded cycle between its u_D and u_C (the
        trapezoid on its pull rows 'A-C' and push-back rows 'E-D', aJ) beside ``hysteresis_aJ``."""
        lab = result.labels
        uC, uD = result.u(result.rows[lab["C"]]), result.u(result.rows[lab["D"]]) if "D" in lab else None
        out = {"protocol_u_C_nm": uC, "protocol_u_D_nm": uD, "u_C_difference_nm": self.fold_C["u_nm"] - uC,
               "u_D_difference_nm": None if uD is None else self.fold_D["u_nm"] - uD}
        if uD is not None:
            push = np.array(sorted((result.u(r), r.P) for r in result.rows if r.branch == "E-D" and r.solver != "jump"))
            out["protocol_cycle_work_aJ"] = _trapezoid(self.pull, uD, uC) - _trapezoid(push, uD, uC)
        return out

    def csv_rows(self) -> list[dict]:
        c = self.columns
        return [{name: (bool(c[name][i]) if name == "stable" else c[name][i].item()) for name in COLUMNS}
                for i in range(len(c["u_nm"]))]


def _trapezoid(rows: np.ndarray, lo: float, hi: float) -> float:
    """int_lo^hi P du on rows (u, P) sorted by u, trapezoid, the ends interpolated."""
    u = np.union1d(rows[(rows[:, 0] > lo) & (rows[:, 0] < hi), 0], [lo, hi])
    return float(np.trapezoid(np.interp(u, rows[:, 0], rows[:, 1]), u))


def spatula_path(spatula, result: PulloffResult, ds: float = 2.0, ds_max: float | None = None,
                 fold_tol: float = 1e-3, margin: float = 1.0, max_points: int = 20_000,
                 progress: bool = False) -> SpatulaPath:
    """The S-shaped path from the protocol's state C of ``result`` (a run on ``spatula``) through
    the folds C and D and along the push-back branch to ``margin`` nm past u_C (module docstring).
    ``ds``, ``ds_max``, ``fold_tol`` (nm): the continuation's first and largest step and the folds'
    accuracy in u; ``progress``: a bar over the points (planned: twice u_C / ds). Raises
    NotConverged if the path does not come back past u_C after a fold where u turns up again
    (within ``max_points``)."""
    if "C" not in result.labels:
        raise ValueError("the pull-off result has no state C (no jump-off)")
    t0 = time.perf_counter()
    pull = Pulloff(spatula, None)
    ctl = pull.ctl
    C = result.rows[result.labels["C"]]
    cont = Continuation(spatula.scene, displacement_setter((0.0, 0.0, 1.0)), ds=ds,
                        ds_max=ds_max if ds_max is not None else 2.0 * ds, fold_tol=fold_tol)

    def stop(p, res):
        if not res.folds or res.folds[-1].kind != "min" or p.segment != len(res.folds):
            return False
        return p.u >= res.folds[0].u + margin

    bar = Progress("spatula continuation", {"path": int(2 * max(result.u(C), ds) / ds)}, enabled=progress,
                   unit="point")
    bar.start("path")
    try:
        res = cont.trace(C.state.to(spatula.model.device), ctl, C.z, stop, max_points=max_points,
                         progress=lambda p: bar.tick(f"u={p.u - result.z_B:8.3f} nm segment {p.segment}"))
        bar.finish()
    finally:
        bar.close()
    if res.message or not res.folds or res.folds[0].kind != "max" or res.folds[-1].kind != "min":
        raise NotConverged(f"the continuation from C (u = {result.u(C):.3f} nm) did not come back past u_C after "
                           f"a fold D ({res.message or 'folds ' + str([f.kind for f in res.folds])})")
    rows = []
    for p in res.points:
        ctl.set_displacement((0.0, 0.0, p.u))
        P, adhered, _, gap = pull.measure(p.state)
        modes = res.segment_index[p.segment]
        rows.append((p.u - result.z_B, P, p.s, p.du_ds, p.segment, modes, modes == 0, p.det_sign, adhered, gap,
                     p.iterations))
    cols = {n: np.array([r[i] for r in rows]) for i, n in enumerate(COLUMNS[:-1])}
    du = np.diff(cols["u_nm"])
    cols["work_aJ"] = np.concatenate([[0.0], np.cumsum(0.5 * (cols["P_nN"][1:] + cols["P_nN"][:-1]) * du)])
    pull_rows = np.array(sorted((result.u(r), r.P) for r in result.rows if r.branch == "A-C" and r.solver != "jump"))

    def fold(f):
        return {"u_nm": f.u - result.z_B, "P_nN": float(cols["P_nN"][f.point]), "point": f.point,
                "bracket_u_nm": f.bracket_u, "eigenvalue": f.eigenvalue}

    return SpatulaPath(cols, fold(res.folds[0]), fold(res.folds[-1]), pull_rows, res, result.z_B, fold_tol,
                       time.perf_counter() - t0)

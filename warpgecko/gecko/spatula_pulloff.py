"""The spatula pull-off protocol (paper section 5, Fig. 7) under displacement control.

The clamp moves normal to the substrate. P is the clamp's reaction along +z (nN): positive when
the clamp pulls the spatula away from the substrate. Phases:

1. approach from the straight, free spatula until the pad has zipped onto the substrate (its
   adhered length exceeds ``zip_fraction`` of the pad; resting on the tip corner is not enough),
2. state B: the clamp height where P = 0 on the adhered branch (secant search); it defines u = 0
   and H_sp,
3. push to A (u = ``u_push``), then pull through the maximum and the jump-off (C, the last stable
   state before it) until the spatula is released (E: no part of the pad closer than
   ``release_gap`` to the substrate, where eq. 21 has fallen below 1 % of its maximum).
   The jump-off releases the pad: from the jump until E the law keeps only its repulsive wall
   (the Control's activation ``attraction`` = 0, ``PadAdhesion``), so the tip, which may still touch the substrate because
   the jump happens below the height of the straight spatula, rests on it but does not re-adhere.
   (With the full law the tip re-adheres at its corner, turns end-on and is held by its end face,
   a rigid-cross-section artefact of the beam model with a capacity ~ w h max|T| >> P_max.)
4. push back from E through the jump-to-contact (D, the last stable state before it) to u = 0.

A jump is a dynamic event: detected when a step moves some node by more than
``jump_factor`` |du| + ``jump_floor`` (a continuous branch moves with the clamp), located by
bisection to ``locate_tol`` and recorded as a marked pair of rows, never as a path of equilibria.
A bisection midpoint whose relaxation has moved that far from the last stable state is stopped
there and counted past the fold (its settling on the far branch would only confirm the jump).
On the pull branch a jump is the jump-off only if, under the full law, it leaves at most
``jump_off_adhered_fraction`` of the adhered length; a smaller loss is the peel front advancing by a
jump of about one element (a mesh coarser than the ~1 nm the front needs), recorded as a
"front jump" marker, and the pull goes on. Every recorded row is a converged equilibrium of the
solver that produced it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .. import so3
from ..progress import Progress
from ..effects.adhesion import ATTRACTION
from ..solvers.result import NotConverged
from ..validation import positive


@dataclass
class Row:
    """One recorded equilibrium (or the two ends of a jump)."""

    z: float  # clamp displacement from its initial position, nm
    P: float  # nN
    branch: str
    state: object
    adhered: float  # adhered pad length (quadrature points with gap < contact_gap), nm
    front: float  # arc length of the adhered point farthest from the tip, nm
    min_gap: float  # nm
    iterations: int
    residual: float
    solver: str
    attraction: float = 1.0  # the factor on the law's attraction when solved (0 between jump-off and E)


@dataclass
class PulloffConfig:
    du: float = 2.0  # nm, pull / push step
    du_approach: float = 5.0  # nm
    u_push: float = -50.0  # nm, state A
    zip_fraction: float = 0.25
    contact_gap: float = 0.5  # nm
    release_gap: float = 1.8  # nm (paper: eq. 21 < 1 % of its maximum beyond 1.8 nm)
    jump_factor: float = 10.0
    jump_floor: float = 2.0  # nm
    locate_tol: float = 0.05  # nm
    jump_off_adhered_fraction: float = 0.5  # a pull-branch jump leaving more adhered length is a front jump
    P_tol: float = 1e-3  # nN, |P| at state B
    max_steps: int = 5000
    locate_max_iter: int = 300_000  # iteration cap of a solve while locating a jump
    max_pull: float = 1000.0  # nm beyond B without release: an error
    push_back: bool = True  # after E, push back through D to B (False: stop at E)
    predictor_rows: int = 2  # rows of the branch a step's prediction extrapolates through (1-3)

    def __post_init__(self):
        for name in ("du", "du_approach", "zip_fraction", "contact_gap", "release_gap", "jump_factor", "jump_floor",
                     "locate_tol", "P_tol", "jump_off_adhered_fraction"):
            positive(name, getattr(self, name))
        if not (isinstance(self.predictor_rows, int) and self.predictor_rows in (1, 2, 3)):
            raise ValueError("predictor_rows (rows a step's prediction extrapolates through) must be 1, 2 or 3; "
                             f"got {self.predictor_rows!r}")
        if not self.u_push < 0:
            raise ValueError(f"u_push (state A displacement, nm) must be < 0; got {self.u_push}")


@dataclass
class PulloffResult:
    rows: list[Row]
    z_B: float  # clamp displacement at state B, nm
    H_sp: float  # clamp height at state B, nm
    labels: dict = field(default_factory=dict)  # state letter -> row index
    wall_s: float = 0.0

    def u(self, row: Row) -> float:
        return row.z - self.z_B


class Pulloff:
    """Runs the protocol on a ``Spatula`` with a ``solver`` (``Relaxation`` or the Newton route
    ``RelaxThenNewton``, which relaxes the steps Newton cannot take: first touches, jumps)."""

    def __init__(self, spatula, solver, config: PulloffConfig | None = None, progress=True):
        self.sp, self.solver = spatula, solver
        self.cfg = config or PulloffConfig()
        self.ctl = spatula.scene.control()
        self.progress = progress
        self._bar = None  # the Progress of a run
        self._phase_z = {}  # clamp displacement of the first solve of each phase of the bar, nm

    # ------------------------------------------------------------------ one equilibrium
    def measure(self, state):
        sp = self.sp
        (R, _), = sp.scene.reactions(state, self.ctl)
        gap, _ = sp.adhesion.pad_state(state, self.ctl)
        on = gap < self.cfg.contact_gap
        front = float(sp.adhesion.quad_S[on].max()) if on.any() else 0.0
        return float(R[0, 2]), float(on.sum() * sp.params.L_p / gap.size), front, float(gap.min())

    def solve(self, z: float, guess, branch: str, required: bool = True, stop=None) -> Row | None:
        """The equilibrium at clamp displacement z from ``guess``. If no solver converges: raise,
        or (``required=False``, used while locating a jump) return None. ``stop``: passed to the
        solver (``Relaxation.solve``, ``RelaxThenNewton.solve``)."""
        self.ctl.set_displacement((0.0, 0.0, z))
        cap = None if required else self.cfg.locate_max_iter  # for relaxation, near a fold
        res = self.solver.solve(guess, self.ctl, max_iter=cap, stop=stop)
        if not res.converged:
            if not required:
                return None
            raise NotConverged(f"{res.method} failed at clamp displacement {z:.4f} nm ({branch}): {res.message}")
        P, adhered, front, gap = self.measure(res.state)
        attraction = float(self.ctl.activation(ATTRACTION)[0])
        if self._bar is not None:
            self._tick(branch, z, f"{branch} z={z:8.2f} nm P={P:7.3f} nN it={res.iterations}")
        return Row(z, P, branch, res.state, adhered, front, gap, res.iterations, res.max_residual, res.method,
                   attraction)

    # ------------------------------------------------------------------ progress bar
    def _plan(self, z: float) -> dict[str, int]:
        """Planned solves of the bar's phases (an estimate, corrected as each phase ends), ``z`` the
        clamp displacement (nm) where the current phase starts: the approach down to its floor
        (``run``), the push to A (exact), the pull from A until the clamp stands higher than the
        straight spatula on its tip (L_sp + h + release_gap above the substrate: beyond that no part
        of the pad reaches it), and the push back over the pull's travel to B."""
        cfg, p, z0 = self.cfg, self.sp.params, self._phase_z
        top = p.L_sp + p.h + cfg.release_gap - self.sp.clamp_height0  # clamp displacement of the bound
        z_A = z0.get("pull A-E", z0.get("push B-A", z) + cfg.u_push)
        z_B = z0["push B-A"] + cfg.du if "push B-A" in z0 else z
        z_E = z0.get("push back E-B", top)
        steps = lambda travel, du: int(np.ceil(max(travel, 0.0) / du)) + 1  # noqa: E731
        return {"approach": steps(self.sp.clamp_height0 - 0.05 * p.L_sp, cfg.du_approach),
                "push B-A": steps(-cfg.u_push, cfg.du), "pull A-E": steps(top - z_A, cfg.du),
                "push back E-B": steps(z_E - z_B, cfg.du) if cfg.push_back else 0}

    def _tick(self, branch: str, z: float, info: str) -> None:
        phase = _PHASE.get(branch, self._bar.phase or "approach")
        if phase != self._bar.phase:
            self._phase_z.setdefault(phase, z)
            plan = self._plan(z)
            later = self._bar.order[self._bar.order.index(phase) + 1:]
            self._bar.start(phase, plan[phase], {k: plan[k] for k in later})
        self._bar.tick(info)

    def _moved(self, a: Row, b: Row) -> float:
        return float(np.abs(b.state.positions() - a.state.positions()).max())

    def _jumped(self, a: Row, b: Row) -> bool:
        """A jump between neighbouring steps: the spatula moved, or its adhered length changed
        (zipping of a pad that hovered just above the substrate), by more than
        jump_factor x |dz| + jump_floor (nm)."""
        limit = self.cfg.jump_factor * abs(b.z - a.z) + self.cfg.jump_floor
        return self._moved(a, b) > limit or abs(b.adhered - a.adhered) > limit

    def _leaves(self, lo: Row, z: float):
        """A relaxation's stop (``Relaxation.solve``) for the solve at z from the stable row ``lo``
        while locating a jump: once its iterate has moved farther from ``lo`` than a jump moves
        (``_jumped``), it is heading past the fold, and relaxing it to its tolerance there (the
        jump's whole settling) would only confirm that."""
        limit = self.cfg.jump_factor * abs(z - lo.z) + self.cfg.jump_floor
        x0 = lo.state.positions()

        def stop(state) -> str:
            moved = float(np.abs(state.positions() - x0).max())
            return f"moved {moved:.3g} nm > {limit:.3g} nm from the stable state: a jump" if moved > limit else ""
        return stop

    def _releases(self, lo: Row, past: Row) -> bool:
        """A pull-branch jump is the jump-off if it leaves at most ``jump_off_adhered_fraction`` of
        the adhered length (under the full law)."""
        return past.adhered <= self.cfg.jump_off_adhered_fraction * lo.adhered

    @staticmethod
    def _predict(path: list[Row], z: float):
        """Predictor: Lagrange extrapolation in z of the positions and of the rotations (rotation
        vectors relative to the last row's) through the branch's last rows ``path`` (up to 3:
        quadratic; 2: the secant), an older row dropped where the step to z is more than twice its
        spacing (the close rows of a bisection); with one row left, the last state itself."""
        last = path[-1]
        pts = [last]
        for r in reversed(path[:-1]):
            if r.z == pts[0].z or 2.0 * abs(pts[0].z - r.z) < abs(z - last.z):
                break
            pts.insert(0, r)
        if len(pts) == 1:
            return last.state
        zs = [p.z for p in pts]
        w = [float(np.prod([(z - zj) / (zi - zj) for j, zj in enumerate(zs) if j != i])) for i, zi in enumerate(zs)]
        st = last.state.copy()
        st.x.assign(sum(wi * p.state.positions() for wi, p in zip(w, pts)))
        q = last.state.rotations()
        phi = sum(wi * so3.rotvec_from_quat(so3.quat_mul(p.state.rotations(), so3.quat_conj(q)))
                  for wi, p in zip(w[:-1], pts[:-1]))
        st.q.assign(so3.quat_mul(so3.quat_from_rotvec(phi), q))
        return st

    def _start(self, path: list[Row], z: float):
        """The start of the step to z: the prediction (``_predict``), unless the last state itself
        has the smaller residual there (after a zipping event the extrapolation would push the pad
        into the substrate)."""
        last = path[-1]
        guess = self._predict(path, z)
        if guess is last.state:
            return guess
        self.ctl.set_displacement((0.0, 0.0, z))
        return min((guess, last.state), key=self._residual_at)

    def _residual_at(self, state) -> float:
        sc = self.sp.scene
        st = state.copy()
        sc.apply_constraints(st, self.ctl)
        return float(sc.residual(*sc.evaluate_forces(st, self.ctl)).max())

    # ------------------------------------------------------------------ a branch with jumps
    def advance(self, rows: list[Row], z_to: float, dz: float, branch: str, jump_label: str, after: str,
                stop=None, on_jump=None, is_jump=None) -> tuple[list[Row], int | None]:
        """Step from rows[-1] towards z_to by dz; at the first jump locate it and record the pair
        (last stable row, jump marker, first row after it); then continue with branch ``after``.
        ``stop(row)`` may end the walk early; ``on_jump()`` runs before the state after the jump is
        solved. ``is_jump(lo, past)``, if given, decides from the last stable row and the equilibrium
        past the jump under the unchanged law whether it is the jump sought; if not, the pair is
        recorded with a "front jump" marker and the walk goes on along ``branch``.
        Returns (rows, index of the last stable row before the jump, or None)."""
        path = [rows[-1]]  # the branch's last rows, for the predictor
        for r in reversed(rows[-self.cfg.predictor_rows:-1]):
            if r.branch != path[0].branch:
                break
            path.insert(0, r)
        last = path[-1]
        sgn = np.sign(z_to - last.z)
        jump_at = None
        for _ in range(self.cfg.max_steps):
            if sgn * (z_to - last.z) <= 1e-9 or (stop is not None and stop(last)):
                break
            z = last.z + sgn * min(dz, abs(z_to - last.z))
            new = self.solve(z, self._start(path, z), branch)
            if jump_at is None and self._jumped(last, new):
                # locate the jump: lo stays on the branch; a midpoint that jumps, or whose solve does
                # not converge (the slowing down next to a fold), lies beyond it and is not recorded
                lo, z_hi = last, new.z
                while abs(z_hi - lo.z) > self.cfg.locate_tol:
                    z_mid = 0.5 * (lo.z + z_hi)
                    mid = self.solve(z_mid, lo.state, branch, required=False, stop=self._leaves(lo, z_mid))
                    if mid is None or self._jumped(lo, mid):
                        z_hi = 0.5 * (lo.z + z_hi)
                    else:
                        rows.append(mid)
                        lo = mid
                if rows[-1] is not lo:
                    rows.append(lo)
                if is_jump is not None:
                    past = self.solve(z_hi, new.state, branch)
                    if not is_jump(lo, past):
                        rows.append(Row(lo.z, lo.P, "front jump", lo.state, lo.adhered, lo.front, lo.min_gap, 0, 0.0,
                                        "jump", lo.attraction))
                        rows.append(past)
                        path, last = [past], past
                        continue
                jump_at = len(rows) - 1
                rows.append(Row(lo.z, lo.P, jump_label, lo.state, lo.adhered, lo.front, lo.min_gap, 0, 0.0, "jump",
                                lo.attraction))
                if on_jump is not None:
                    on_jump()
                after_row = self.solve(z_hi, new.state, after)  # first equilibrium past the jump
                rows.append(after_row)
                branch, last, path = after, after_row, [after_row]
                continue
            rows.append(new)
            path, last = (path + [new])[-self.cfg.predictor_rows:], new
        return rows, jump_at

    # ------------------------------------------------------------------ the protocol
    def run(self, state=None) -> PulloffResult:
        t0 = time.perf_counter()
        cfg, p = self.cfg, self.sp.params
        self._phase_z = {}
        self._bar = Progress("spatula pull-off", self._plan(0.0), enabled=self.progress)
        try:
            state = self.sp.model.state() if state is None else state
            rows = [self.solve(0.0, state, "approach")]
            # 1. approach until zipped
            floor = -self.sp.clamp_height0 + 0.05 * p.L_sp
            rows, _ = self.advance(rows, floor, cfg.du_approach, "approach", "jump-to-contact (approach)", "approach",
                                   stop=lambda r: r.adhered >= cfg.zip_fraction * p.L_p)
            if rows[-1].adhered < cfg.zip_fraction * p.L_p:
                raise NotConverged("the pad did not zip onto the substrate during the approach")
            approach = rows
            # 2. state B: P = 0 on the adhered branch
            B = self._find_zero(rows[-1])
            z_B = B.z
            out = [r for r in approach]
            B.branch = "B"
            out.append(B)
            labels = {}
            # 3. push to A, pull to release
            rows, _ = self.advance([B], z_B + cfg.u_push, cfg.du, "B-A", "", "B-A")
            out += rows[1:]
            labels["A"] = len(out) - 1
            rows[-1] = _relabel(rows[-1], "A-C")
            rows, c = self.advance([rows[-1]], z_B + cfg.max_pull, cfg.du, "A-C", "jump-off", "C-E",
                                   stop=lambda r: r.branch == "C-E" and r.min_gap > cfg.release_gap,
                                   on_jump=lambda: self.ctl.set_activation(ATTRACTION, 0.0), is_jump=self._releases)
            self.ctl.set_activation(ATTRACTION, 1.0)
            if c is None or rows[-1].min_gap <= cfg.release_gap:
                raise NotConverged(f"no jump-off and release within u = {cfg.max_pull} nm of state B")
            rows.append(self.solve(rows[-1].z, rows[-1].state, "C-E"))  # E with the full law again
            base = len(out)
            out += rows[1:]
            labels["C"] = base + c - 1
            labels["E"] = len(out) - 1
            # 4. push back to B
            if cfg.push_back:
                rows, d = self.advance([_relabel(rows[-1], "E-D")], z_B, cfg.du, "E-D", "jump-to-contact", "D-B")
                base = len(out)
                out += rows[1:]
                if d is not None:
                    labels["D"] = base + d - 1
            labels["B"] = next(i for i, r in enumerate(out) if r.branch == "B")
            self._bar.finish()
        finally:
            self._bar.close()
            self._bar = None
        return PulloffResult(out, z_B, self.sp.clamp_height0 + z_B, labels, time.perf_counter() - t0)

    def _find_zero(self, start: Row) -> Row:
        """State B: P = 0 on the adhered branch. Steps towards P = 0 from ``start``; a sign change is
        refined by secant steps alternating with bisection. A bracket that shrinks below 1e-4 nm
        without |P| <= P_tol holds a jump (a further zipping event, not a zero): the search goes on
        from the state past it."""
        cfg = self.cfg
        a, path = start, [start]  # the search's last rows, for the predictor
        for _ in range(cfg.max_steps):
            step = -cfg.du if a.P > 0 else cfg.du
            b = self.solve(a.z + step, self._start(path, a.z + step), "approach")
            path = (path + [b])[-self.cfg.predictor_rows:]
            if abs(b.P) <= cfg.P_tol:
                return b
            if np.sign(b.P) != np.sign(a.P):
                found = self._refine_zero(a, b)
                if found is not None:
                    return found
                path = [b]  # past a jump: no extrapolation across it
            a = b
        raise NotConverged(f"state B (P = 0) not found within {cfg.max_steps} steps of {cfg.du} nm")

    def _refine_zero(self, a: Row, b: Row) -> Row | None:
        """The zero of P between rows a and b of opposite sign, or None where P jumps there."""
        for k in range(200):
            lo, hi = sorted([a.z, b.z])
            if hi - lo < 1e-4:
                return None
            z = b.z - b.P * (b.z - a.z) / (b.P - a.P)
            if k % 2 or not lo < z < hi:
                z = 0.5 * (lo + hi)
            c = self.solve(z, a.state if abs(a.z - z) < abs(b.z - z) else b.state, "approach")
            if abs(c.P) <= self.cfg.P_tol:
                return c
            a, b = (a, c) if np.sign(c.P) != np.sign(a.P) else (b, c)
        return None


#: the phase of the progress bar that a solve on each branch belongs to
_PHASE = {"approach": "approach", "B": "approach", "B-A": "push B-A", "A-C": "pull A-E", "C-E": "pull A-E",
          "E-D": "push back E-B", "D-B": "push back E-B"}


def _relabel(row: Row, branch: str) -> Row:
    return Row(row.z, row.P, branch, row.state, row.adhered, row.front, row.min_gap, row.iterations, row.residual,
               row.solver, row.attraction)


STABLE = ("approach", "B", "B-A", "A-C", "C-E", "E-D", "D-B")


def summary(result: PulloffResult, spatula) -> dict:
    """The numbers the paper reports (section 5), from a pull-off result."""
    rows, lab, p = result.rows, result.labels, spatula.params
    pull = [r for r in rows if r.branch == "A-C"]
    i_max = int(np.argmax([r.P for r in pull]))
    P_max = pull[i_max].P
    # release: beyond this displacement the pull never again sees |P| above 1 % of P_max
    after = [r for r in rows if r.branch in ("A-C", "C-E")]
    loud = [result.u(r) for r in after if abs(r.P) > 0.01 * P_max]
    out = {
        "P_max_nN": P_max,
        "u_at_P_max_nm": result.u(pull[i_max]),
        "u_jump_off_nm": result.u(rows[lab["C"]]),
        "u_release_nm": max(loud),
        "u_free_nm": result.u(rows[lab["E"]]),
        "u_jump_to_contact_nm": result.u(rows[lab["D"]]) if "D" in lab else None,
        "H_sp_nm": result.H_sp,
        "pad_area_um2": p.pad_area_um2(),
        "rigid_pulloff_uN": p.rigid_pulloff_uN(),
        "n_elements": p.n_pad + p.n_shaft,
        "n_pad_elements": p.n_pad,
        "adhesion": p.adhesion,
        "quadrature": p.quadrature,
        "n_rows": len(rows),
        "iterations_total": int(sum(r.iterations for r in rows)),
    }
    out["states"] = {k: {"u_nm": result.u(rows[i]), "P_nN": rows[i].P} for k, i in sorted(lab.items())}
    return out


def csv_rows(result: PulloffResult) -> list[dict]:
    """One row per recorded equilibrium (or jump marker): what it is, where, and how it was solved.
    ``kind``: 'equilibrium', or 'jump' for the marker row of a jump (a copy of the last stable state
    before it, not a new equilibrium)."""
    return [{"u_nm": result.u(r), "P_nN": r.P, "branch": r.branch,
             "kind": "jump" if r.solver == "jump" else "equilibrium", "clamp_height_nm": result.H_sp + result.u(r),
             "adhered_nm": r.adhered, "front_S_nm": r.front, "min_gap_nm": r.min_gap, "iterations": r.iterations,
             "residual": r.residual, "solver": r.solver} for r in result.rows]


def newton_check(result: PulloffResult, newton) -> np.ndarray:
    """Recompute every recorded equilibrium of the stable branches with ``newton`` (warm-started
    from the relaxation's state at the same clamp displacement and with the same attraction
    factor); returns rows of (u_nm, P_relax_nN, P_newton_nN, median measured order of convergence
    of that solve (NaN where too few iterations show it), 1 if ``newton`` did not converge within
    its iterations and Newton with the exact tangent recomputed the row, else 0). With the paper's
    approximate adhesion tangent (linear convergence) the rows next to a fold (the located ends of
    the jumps, where the tangent is nearly singular) may need that. Raises NotConverged where both
    fail."""
    from ..solvers.newton import Newton

    ctl = newton.scene.control()
    exact = None
    out = []
    for r in result.rows:
        if r.branch not in STABLE or r.branch == "approach":
            continue
        ctl.set_activation(ATTRACTION, r.attraction)
        ctl.set_displacement((0.0, 0.0, r.z))
        res, used_exact = newton.solve(r.state, ctl), 0
        if not res.converged and not newton.exact:
            exact = exact or Newton(newton.scene, tol=newton.tol, max_iter=newton.max_iter, tangent="exact")
            res, used_exact = exact.solve(r.state, ctl), 1
        if not res.converged:
            raise NotConverged(f"Newton failed at u = {result.u(r):.3f} nm ({r.branch}): {res.message}")
        (R, _), = newton.scene.reactions(res.state, ctl)
        out.append((result.u(r), r.P, float(R[0, 2]),
                    float(np.median(res.rates)) if res.rates and not used_exact else np.nan, used_exact))
    return np.array(out)

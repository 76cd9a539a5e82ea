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
A midpoint that the route solves starts, as a step does, from the prediction (``_predict``)
through the branch's stable rows up to the last one, or from that last stable state where it has
the smaller residual.
A bisection midpoint whose relaxation has moved that far from the last stable state is stopped
there and counted past the fold (its settling on the far branch would only confirm the jump). With
``locate_solver="newton"`` (the Newton route's setting, ``config_for``) a midpoint is Newton's alone,
from the last stable state with the clamp's linear predictor, where Newton alone also took the step
onto the last stable row before the jump: where it does not converge, the midpoint lies past the
fold, and no relaxation runs (beyond a fold there is no equilibrium next to the stable branch for
Newton to reach, while the relaxation creeps away from it slowly). Where that step needed the
relaxation, the midpoints take the whole route: a pad mesh coarser than its peel zone advances its
front by small jumps within a step, which Newton cannot follow and the relaxation crosses without
moving as far as a jump (on the 100 + 10 mesh with 5 nm steps Newton alone put C 1 nm before the
jump-off, at the first of them).
On the pull branch a jump is the jump-off only if, under the full law, it leaves at most
``jump_off_adhered_fraction`` of the adhered length; a smaller loss is the peel front advancing by a
jump of about one element (a mesh coarser than the ~1 nm the front needs), recorded as a
"front jump" marker, and the pull goes on. A pull step that loses adhered length and leaves at
most that fraction of it is a jump too, however little it moved (a stiff pad can peel in one step
that moves less than the limit; docs/model.md, "A jump-off that moves little"). With one point
per element (the default ``quadrature="exact"``) any pull that peels the pad down to its tip corner
passes such a step (the adhered length counts whole points: the last step before the corner alone
goes from at least two to one), so the end-on hold is not reached with the attraction on. Every
recorded row is a converged equilibrium of the solver that produced it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

import warp as wp

from .. import so3
from ..state import State
from ..progress import Progress
from ..effects.adhesion import ATTRACTION
from ..solvers.hybrid import RelaxThenNewton
from ..solvers.result import NotConverged
from ..validation import choice, positive


@dataclass
class Row:
    """One recorded equilibrium (or the two ends of a jump)."""

    z: float  # clamp displacement from its initial position, nm
    P: float  # nN
    branch: str
    state: object  # a one-copy State in host memory (CPU arrays) whatever the solve's device (``_Batch``)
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
    locate_solver: str = "route"  # who solves a bisection midpoint: "route" (the whole solver) or "newton" (alone)

    def __post_init__(self):
        for name in ("du", "du_approach", "zip_fraction", "contact_gap", "release_gap", "jump_factor", "jump_floor",
                     "locate_tol", "P_tol", "jump_off_adhered_fraction"):
            positive(name, getattr(self, name))
        choice("locate_solver", self.locate_solver, ("route", "newton"))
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
    # iterations of every solve the protocol asked for (relaxation iterations, implicit steps,
    # Newton iterations), the solves of a jump's bisection that did not converge included; the
    # rows' own ``iterations`` count only the recorded equilibria
    solver_iterations: int = 0

    def u(self, row: Row) -> float:
        return row.z - self.z_B


def config_for(du: float, solver: str) -> PulloffConfig:
    """The protocol's settings for a route (``solver_route``'s ``solver``) and step ``du`` (nm):
    relaxation alone starts each step from the quadratic prediction (fewer iterations), the Newton
    route from the secant (from the quadratic one Newton failed on more steps, docs/benchmarks.md)
    and solves the midpoints that locate a jump by Newton alone (``locate_solver``)."""
    relax = solver == "relax"
    return PulloffConfig(du=du, predictor_rows=3 if relax else 2, locate_solver="route" if relax else "newton")


#: what ends one copy's run with its reason (in a batch the others go on); anything else is a bug
COPY_FAILURES = (NotConverged, ValueError, ArithmeticError, np.linalg.LinAlgError)


@dataclass(frozen=True)
class Prediction:
    """A predicted state (``CopyProtocol._predict``): the Lagrange extrapolation with ``weights``
    through the one-copy ``states`` of the positions and of the rotations (as rotation vectors
    relative to the last state's), the velocities those of the last state. It is evaluated where a
    round's guesses are assembled (``_Batch.assemble``), every prediction of the round at once."""

    weights: tuple
    states: tuple


def _extrapolate(preds: list[Prediction]) -> list[dict[str, np.ndarray]]:
    """Each prediction's fields {"x": positions (nm), "q": rotations}; those through as many states
    in one pass."""
    out: list = [None] * len(preds)
    groups: dict[int, list[int]] = {}
    for i, p in enumerate(preds):
        groups.setdefault(len(p.weights), []).append(i)
    for k, idx in groups.items():
        w = np.array([preds[i].weights for i in idx])[:, :, None, None]
        X = np.stack([[s.positions() for s in preds[i].states] for i in idx])
        Q = np.stack([[s.rotations() for s in preds[i].states] for i in idx])
        q = Q[:, -1]
        x, phi = 0, 0
        for j in range(k):
            x = x + w[:, j] * X[:, j]
        for j in range(k - 1):
            phi = phi + w[:, j] * so3.spin_between(Q[:, j], q)
        q = so3.quat_mul(so3.quat_from_rotvec(phi), q)
        for c, i in enumerate(idx):
            out[i] = {"x": x[c], "q": q[c]}
    return out


@dataclass
class Request:
    """What a copy's protocol asks for: the equilibrium at clamp displacement ``z`` (nm) from the
    first of ``guesses`` (one-copy States or ``Prediction``s) or, where there are two, from the one
    with the smaller residual at z;
    ``required``: a solve that fails ends the copy's run (else the protocol gets None: locating
    a jump); ``attraction``: the factor on the law's attraction (``ATTRACTION``); ``stop``: None or
    callable(the copy's positions, nm) -> reason, asked by a relaxation after each unconverged
    chunk: a non-empty reason ends the copy's solve there, not converged (``Relaxation.solve``);
    ``newton_only``: the Newton route solves it by Newton first alone (``RelaxThenNewton.solve``);
    ``z_B``: the clamp displacement of state B (nm) once the protocol has found it, else None (a
    failure names its u = z - z_B, the CSV's abscissa)."""

    z: float
    guesses: tuple
    branch: str
    required: bool
    attraction: float
    stop: object = None
    newton_only: bool = False
    z_B: float | None = None


class CopyProtocol:
    """The pull-off protocol of one copy (module docstring) as a generator of ``Request``s:
    ``run()`` yields a request and receives the ``Row`` solved for it (None where a request that
    was not required did not converge), and returns the ``PulloffResult``. It knows no solver and
    no other copy: ``drive`` runs any number of them in lockstep, one batched solve per round.
    ``params``: the copy's ``SpatulaParams``; ``clamp_height0``: its initial clamp height (nm)."""

    def __init__(self, config: PulloffConfig, params, clamp_height0: float, bar: Progress | None = None):
        self.cfg, self.p, self.clamp_height0 = config, params, float(clamp_height0)
        self.attraction = 1.0
        self._bar = bar
        self._phase_z = {}  # clamp displacement of the first solve of each phase of the bar, nm
        self.z_B = None  # clamp displacement of state B (nm), once found

    # ------------------------------------------------------------------ one equilibrium
    def solve(self, z: float, guess, branch: str, required: bool = True, alternative=None, stop=None,
              newton_only: bool = False):
        """(generator) The equilibrium at clamp displacement z from ``guess`` (or ``alternative``,
        where its residual at z is smaller): a Row, or None where ``required`` is False and the
        solve did not converge. ``stop``: callable(copy's positions, nm) -> reason, asked by a
        relaxation after each unconverged chunk (``Request.stop``); ``newton_only``: see
        ``Request``."""
        guesses = (guess,) if alternative is None else (guess, alternative)
        row = yield Request(float(z), guesses, branch, required, self.attraction, stop, newton_only, self.z_B)
        if row is not None and self._bar is not None:
            self._tick(branch, z, f"{branch} z={z:8.2f} nm P={row.P:7.3f} nN it={row.iterations}")
        return row

    # ------------------------------------------------------------------ progress bar
    def _plan(self, z: float) -> dict[str, int]:
        """Planned solves of the bar's phases (an estimate, corrected as each phase ends), ``z`` the
        clamp displacement (nm) where the current phase starts: the approach down to its floor
        (``run``), the push to A (exact), the pull from A until the clamp stands higher than the
        straight spatula on its tip (L_sp + h + release_gap above the substrate: beyond that no part
        of the pad reaches it), and the push back over the pull's travel to B."""
        cfg, p, z0 = self.cfg, self.p, self._phase_z
        top = p.L_sp + p.h + cfg.release_gap - self.clamp_height0  # clamp displacement of the bound
        z_A = z0.get("pull A-E", z0.get("push B-A", z) + cfg.u_push)
        z_B = z0["push B-A"] + cfg.du if "push B-A" in z0 else z
        z_E = z0.get("push back E-B", top)
        steps = lambda travel, du: int(np.ceil(max(travel, 0.0) / du)) + 1  # noqa: E731
        return {"approach": steps(self.clamp_height0 - 0.05 * p.L_sp, cfg.du_approach),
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
        limit = self._jump_limit(b.z - a.z)
        return self._moved(a, b) > limit or abs(b.adhered - a.adhered) > limit

    def _jump_limit(self, dz: float) -> float:
        """How far (nm) a step of dz nm may move the spatula on a continuous branch."""
        return self.cfg.jump_factor * abs(dz) + self.cfg.jump_floor

    def _leaves(self, lo: Row, z: float):
        """A relaxation's stop (``Relaxation.solve``) for the solve at z from the stable row ``lo``
        while locating a jump: once its iterate has moved farther from ``lo`` than a jump moves
        (``_jumped``), it is heading past the fold, and relaxing it to its tolerance there (the
        jump's whole settling) would only confirm that."""
        limit = self._jump_limit(z - lo.z)
        x0 = lo.state.positions()

        def stop(x) -> str:
            moved = float(np.abs(x - x0).max())
            return f"moved {moved:.3g} nm > {limit:.3g} nm from the stable state: a jump" if moved > limit else ""
        return stop

    def _releases(self, lo: Row, past: Row) -> bool:
        """A pull-branch jump is the jump-off if it leaves at most ``jump_off_adhered_fraction`` of
        the adhered length (under the full law)."""
        return past.adhered <= self.cfg.jump_off_adhered_fraction * lo.adhered

    @staticmethod
    def _predict(path: list[Row], z: float):
        """Predictor: Lagrange extrapolation in z through the branch's last rows ``path`` (up to 3:
        quadratic; 2: the secant; ``Prediction``), an older row dropped where the step to z is more
        than twice its spacing (the close rows of a bisection); with one row left, the last state
        itself."""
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
        return Prediction(tuple(w), tuple(p.state for p in pts))

    def _step(self, path: list[Row], z: float, branch: str):
        """(generator) The step to z: from the prediction (``_predict``), unless the last state
        itself has the smaller residual there (after a zipping event the extrapolation would push
        the pad into the substrate)."""
        last = path[-1]
        guess = self._predict(path, z)
        return (yield from self.solve(z, guess, branch, alternative=None if guess is last.state else last.state))

    # ------------------------------------------------------------------ a branch with jumps
    def advance(self, rows: list[Row], z_to: float, dz: float, branch: str, jump_label: str, after: str,
                stop=None, on_jump=None, is_jump=None):
        """(generator) Step from rows[-1] towards z_to by dz; at the first jump locate it and record
        the pair (last stable row, jump marker, first row after it); then continue with branch
        ``after``. ``stop(row)`` may end the walk early; ``on_jump()`` runs before the state after
        the jump is solved. ``is_jump(lo, past)``, if given, decides from the last stable row and the
        equilibrium past the jump under the unchanged law whether it is the jump sought; if not, the
        pair is recorded with a "front jump" marker and the walk goes on along ``branch``. With
        ``is_jump``, a step that loses adhered length and passes ``is_jump`` is a jump too, however
        little it moved (``_jumped``'s limit): located and recorded like one.
        Returns (rows, index of the last stable row before the jump, or None)."""
        path = [rows[-1]]  # the branch's last rows, for the predictor
        for r in reversed(rows[-self.cfg.predictor_rows:-1]):
            if r.branch != path[0].branch:
                break
            path.insert(0, r)
        last = path[-1]
        sgn = np.sign(z_to - last.z)
        jump_at = None

        def jumps(a: Row, b: Row) -> bool:
            # a jump moves the spatula (``_jumped``); with a jump test, a step that loses adhered
            # length and passes it is one too, however little it moved (a stiff pad's release)
            return self._jumped(a, b) or (is_jump is not None and b.adhered < a.adhered and is_jump(a, b))
        for _ in range(self.cfg.max_steps):
            if sgn * (z_to - last.z) <= 1e-9 or (stop is not None and stop(last)):
                break
            z = last.z + sgn * min(dz, abs(z_to - last.z))
            new = yield from self._step(path, z, branch)
            if jump_at is None and jumps(last, new):
                # locate the jump: lo stays on the branch; a midpoint that jumps, or whose solve does
                # not converge (the slowing down next to a fold), lies beyond it and is not recorded
                lo, z_hi = last, new.z
                newton_only = self.cfg.locate_solver == "newton" and last.solver == "newton"
                near = path  # the branch's last rows up to lo: a midpoint starts from their prediction
                while abs(z_hi - lo.z) > self.cfg.locate_tol:
                    z_mid = 0.5 * (lo.z + z_hi)
                    guess = lo.state if newton_only else self._predict(near, z_mid)
                    mid = yield from self.solve(z_mid, guess, branch, required=False, stop=self._leaves(lo, z_mid),
                                                newton_only=newton_only,
                                                alternative=None if guess is lo.state else lo.state)
                    if mid is None or jumps(lo, mid):
                        z_hi = 0.5 * (lo.z + z_hi)
                    else:
                        rows.append(mid)
                        lo, near = mid, (near + [mid])[-self.cfg.predictor_rows:]
                if rows[-1] is not lo:
                    rows.append(lo)
                if is_jump is not None:
                    past = yield from self.solve(z_hi, new.state, branch)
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
                after_row = yield from self.solve(z_hi, new.state, after)  # first equilibrium past the jump
                rows.append(after_row)
                branch, last, path = after, after_row, [after_row]
                continue
            rows.append(new)
            path, last = (path + [new])[-self.cfg.predictor_rows:], new
        return rows, jump_at

    # ------------------------------------------------------------------ the protocol
    def _set_attraction(self, value: float) -> None:
        self.attraction = float(value)

    def run(self, state):
        """(generator) The whole protocol from ``state`` (the copy's initial state)."""
        t0 = time.perf_counter()
        cfg, p = self.cfg, self.p
        self._phase_z = {}
        self.z_B = None
        rows = [(yield from self.solve(0.0, state, "approach"))]
        # 1. approach until zipped
        floor = -self.clamp_height0 + 0.05 * p.L_sp
        rows, _ = yield from self.advance(rows, floor, cfg.du_approach, "approach", "jump-to-contact (approach)",
                                          "approach", stop=lambda r: r.adhered >= cfg.zip_fraction * p.L_p)
        if rows[-1].adhered < cfg.zip_fraction * p.L_p:
            raise NotConverged("the pad did not zip onto the substrate during the approach")
        approach = rows
        # 2. state B: P = 0 on the adhered branch
        B = yield from self._find_zero(rows[-1])
        z_B = self.z_B = B.z
        out = [r for r in approach]
        B.branch = "B"
        out.append(B)
        labels = {}
        # 3. push to A, pull to release
        rows, _ = yield from self.advance([B], z_B + cfg.u_push, cfg.du, "B-A", "", "B-A")
        out += rows[1:]
        labels["A"] = len(out) - 1
        rows[-1] = _relabel(rows[-1], "A-C")
        rows, c = yield from self.advance([rows[-1]], z_B + cfg.max_pull, cfg.du, "A-C", "jump-off", "C-E",
                                          stop=lambda r: r.branch == "C-E" and r.min_gap > cfg.release_gap,
                                          on_jump=lambda: self._set_attraction(0.0), is_jump=self._releases)
        self._set_attraction(1.0)
        if c is None or rows[-1].min_gap <= cfg.release_gap:
            raise NotConverged(f"no jump-off and release within u = {cfg.max_pull} nm of state B")
        rows.append((yield from self.solve(rows[-1].z, rows[-1].state, "C-E")))  # E with the full law again
        base = len(out)
        out += rows[1:]
        labels["C"] = base + c - 1
        labels["E"] = len(out) - 1
        # 4. push back to B
        if cfg.push_back:
            rows, d = yield from self.advance([_relabel(rows[-1], "E-D")], z_B, cfg.du, "E-D", "jump-to-contact",
                                              "D-B")
            base = len(out)
            out += rows[1:]
            if d is not None:
                labels["D"] = base + d - 1
        labels["B"] = next(i for i, r in enumerate(out) if r.branch == "B")
        return PulloffResult(out, z_B, self.clamp_height0 + z_B, labels, time.perf_counter() - t0)

    def _find_zero(self, start: Row):
        """(generator) State B: P = 0 on the adhered branch. Steps towards P = 0 from ``start``; a
        sign change is refined by secant steps alternating with bisection. A bracket that shrinks
        below 1e-4 nm without |P| <= P_tol holds a jump (a further zipping event, not a zero): the
        search goes on from the state past it."""
        cfg = self.cfg
        a, path = start, [start]  # the search's last rows, for the predictor
        for _ in range(cfg.max_steps):
            step = -cfg.du if a.P > 0 else cfg.du
            b = yield from self._step(path, a.z + step, "approach")
            path = (path + [b])[-self.cfg.predictor_rows:]
            if abs(b.P) <= cfg.P_tol:
                return b
            if np.sign(b.P) != np.sign(a.P):
                found = yield from self._refine_zero(a, b)
                if found is not None:
                    return found
                path = [b]  # past a jump: no extrapolation across it
            a = b
        raise NotConverged(f"state B (P = 0) not found within {cfg.max_steps} steps of {cfg.du} nm")

    def _refine_zero(self, a: Row, b: Row):
        """(generator) The zero of P between rows a and b of opposite sign, or None where P jumps there."""
        for k in range(200):
            lo, hi = sorted([a.z, b.z])
            if hi - lo < 1e-4:
                return None
            z = b.z - b.P * (b.z - a.z) / (b.P - a.P)
            if k % 2 or not lo < z < hi:
                z = 0.5 * (lo + hi)
            c = yield from self.solve(z, a.state if abs(a.z - z) < abs(b.z - z) else b.state, "approach")
            if abs(c.P) <= self.cfg.P_tol:
                return c
            a, b = (a, c) if np.sign(c.P) != np.sign(a.P) else (b, c)
        return None


class Pulloff:
    """Runs the protocol on a ``Spatula`` (of one copy) with a ``solver`` (``Relaxation`` or the
    Newton route ``RelaxThenNewton``, which relaxes the steps Newton cannot take: first touches,
    jumps); ``run`` raises NotConverged where the protocol cannot go on. A spatula of several
    copies: ``warpgecko.gecko.spatula_batch``."""

    def __init__(self, spatula, solver, config: PulloffConfig | None = None, progress=True):
        if spatula.model.n_copies != 1:
            raise ValueError("Pulloff runs one copy; for a batch use warpgecko.gecko.spatula_batch")
        self.sp, self.solver = spatula, solver
        self.cfg = config or PulloffConfig()
        self.ctl = spatula.scene.control()
        self.progress = progress

    def solve(self, z: float, guess, branch: str, required: bool = True) -> Row | None:
        """The equilibrium at clamp displacement z (nm) from ``guess``. If the solver does not
        converge: raise NotConverged, or (``required=False``) return None."""
        row, = solve_requests(self.sp, self.solver, [Request(float(z), (guess,), branch, required, 1.0)],
                              self.sp.scene.state(), self.ctl, self.cfg)
        if isinstance(row, NotConverged):
            raise row
        return row

    def measure(self, state):
        """(P nN, adhered length nm, front S nm, lowest gap nm) of ``state`` under the current control."""
        return measure_copies(self.sp, state, self.ctl, self.cfg)[0]

    def run(self, state=None) -> PulloffResult:
        proto = CopyProtocol(self.cfg, self.sp.params, self.sp.clamp_height0)
        bar = proto._bar = Progress("spatula pull-off", proto._plan(0.0), enabled=self.progress)
        try:
            outcome = drive(self.sp, self.solver, [proto], state, self.cfg)[0]
            if isinstance(outcome, Exception):
                raise outcome
            bar.finish()
        finally:
            bar.close()
        return outcome


def measure_copies(spatula, state, control, cfg: PulloffConfig) -> list[tuple[float, float, float, float]]:
    """Per copy of ``spatula``: (P nN, adhered pad length nm, S of the adhered point farthest from
    the tip nm, lowest gap nm) at ``state`` under ``control``. P is the clamp's reaction along +z;
    the adhered length counts the quadrature points with gap < ``cfg.contact_gap``."""
    sp, B = spatula, spatula.model.n_copies
    (R, _), = sp.scene.reactions(state, control)
    gap, _ = sp.adhesion.pad_state(state, control)
    gap = gap.reshape(B, -1)
    S = sp.adhesion.quad_S.reshape(B, -1)
    out = []
    for c in range(B):
        on = gap[c] < cfg.contact_gap
        front = float(S[c][on].max()) if on.any() else 0.0
        L_p = (sp.copy_params[c] if sp.copy_params else sp.params).L_p
        out.append((float(R[c, 2]), float(on.sum() * L_p / gap[c].size), front, float(gap[c].min())))
    return out


class _Batch:
    """Moves per-copy states (each a one-copy ``State``) into and out of a batch ``State``. The
    per-copy states (the protocols' rows and guesses) live in host memory, Warp arrays on the CPU,
    whatever the batch's device: the protocols read and extrapolate them at every step, and on a GPU
    each such read of a device array would be a transfer that waits for the device, B of them per
    field and round. A batch state goes to the host in one transfer per field (``split``) and comes
    back in one (``assemble``). Whoever launches kernels on a row's state moves it first
    (``State.to``)."""

    def __init__(self, model):
        self.model = model
        self.nodes, self.frames = model.copy_slices("node"), model.copy_slices("frame")

    def assemble(self, states: list, into: State) -> None:
        """``into`` <- the copies' states or ``Prediction``s (None: keep that copy's part of ``into``)."""
        pred = [c for c, st in enumerate(states) if isinstance(st, Prediction)]
        fields = dict(zip(pred, _extrapolate([states[c] for c in pred])))  # a prediction's x and q
        base = [st.states[-1] if c in fields else st for c, st in enumerate(states)]  # and the rest
        if self.model.n_copies == 1:
            if base[0] is not None:
                into.assign(base[0])
                for name, h in fields.get(0, {}).items():
                    getattr(into, name).assign(h)
            return
        for name, slices in (("x", self.nodes), ("v", self.nodes), ("q", self.frames), ("w", self.frames)):
            arr = getattr(into, name)
            h = arr.numpy()
            for c, (sl, st) in enumerate(zip(slices, base)):
                if name in fields.get(c, {}):
                    h[sl] = fields[c][name]
                elif st is not None:
                    h[sl] = getattr(st, name).numpy()
            arr.assign(h)

    def split(self, state: State, copies) -> dict:
        """One-copy States of ``copies`` of ``state``: views of one host copy of each field (a copy's
        arrays share no element with another copy's, nor with ``state``)."""
        if self.model.n_copies == 1:
            return {0: state.to("cpu")} if 0 in copies else {}
        arrays = {k: getattr(state, k) for k in ("x", "v", "q", "w")}
        # one host copy per field (on the CPU numpy() is a view of ``state``, on a GPU a transfer)
        hs = {k: a.numpy().copy() if a.device.is_cpu else a.numpy() for k, a in arrays.items()}
        return {c: State(*(wp.array(hs[k][sl], dtype=arrays[k].dtype, device="cpu", copy=False)
                           for k, sl in (("x", self.nodes[c]), ("q", self.frames[c]), ("v", self.nodes[c]),
                                         ("w", self.frames[c])))) for c in copies}


def drive(spatula, solver, protocols: list[CopyProtocol], state=None, cfg: PulloffConfig | None = None,
          on_round=None) -> list:
    """Run one ``CopyProtocol`` per copy of ``spatula`` in lockstep: each round gathers every
    running copy's request, solves them in one batched call of ``solver`` (``copies``: the copies
    asking), and sends each copy its own Row. ``state``: the batch's initial state (default the
    reference). Returns per copy its ``PulloffResult`` or the exception that ended its run (one
    of ``COPY_FAILURES``, e.g. a ``NotConverged`` naming the solve; one copy's failure does not
    stop the others).
    ``on_round(n_running)`` is called after each round."""
    m = spatula.model
    B = m.n_copies
    if len(protocols) != B:
        raise ValueError(f"drive needs one protocol per copy ({B}); got {len(protocols)}")
    cfg = cfg or protocols[0].cfg
    if any(p.cfg.locate_solver == "newton" for p in protocols) and not isinstance(solver, RelaxThenNewton):
        raise ValueError(f"PulloffConfig.locate_solver='newton' needs the Newton route (RelaxThenNewton); "
                         f"the solver is a {type(solver).__name__}: use locate_solver='route'")
    batch = _Batch(m)
    work = spatula.scene.state() if state is None else state.copy()
    initial = batch.split(work, range(B))
    ctl = spatula.scene.control()
    outcome: list = [None] * B
    gens = [proto.run(initial[c]) for c, proto in enumerate(protocols)]
    req: list = [None] * B
    spent = np.zeros(B, dtype=np.int64)  # per copy the iterations of all its solves

    def advance(c, value):
        try:
            req[c] = gens[c].send(value)
        except StopIteration as done:
            req[c], outcome[c] = None, done.value
        except COPY_FAILURES as exc:
            req[c], outcome[c] = None, exc

    for c in range(B):
        advance(c, None)
    while any(r is not None for r in req):
        answers = solve_requests(spatula, solver, req, work, ctl, cfg, batch, spent)
        for c, ans in enumerate(answers):
            if isinstance(ans, NotConverged):
                gens[c].close()
                req[c], outcome[c] = None, ans
            elif req[c] is not None:
                advance(c, ans)
        if on_round is not None:
            on_round(int(sum(r is not None for r in req)))
    for c, o in enumerate(outcome):
        if isinstance(o, PulloffResult):
            o.solver_iterations = int(spent[c])
    return outcome


def solve_requests(spatula, solver, req: list, work, ctl, cfg: PulloffConfig, batch=None, spent=None) -> list:
    """One batched solve of the copies' requests ``req`` (None: a copy not asking) from ``work``
    (the batch state, overwritten with the guesses) under ``ctl`` (set per copy): per copy its
    Row, None (a request not required that did not converge, or no request) or a NotConverged
    naming the failed solve of a required one. ``spent`` (per copy, optional): the asking copies'
    iterations of this solve are added to it, converged or not."""
    m = spatula.model
    B = m.n_copies
    batch = batch or _Batch(m)
    asking = np.array([r is not None for r in req])
    disp = np.zeros((B, 3))
    act = ctl.activation(ATTRACTION)
    for c in np.flatnonzero(asking):
        disp[c, 2], act[c] = req[c].z, req[c].attraction
    ctl.set_displacement(disp)
    ctl.set_activation(ATTRACTION, act)
    batch.assemble([r.guesses[0] if r is not None else None for r in req], work)
    two = [c for c in np.flatnonzero(asking) if len(req[c].guesses) > 1]
    if two:  # the guess with the smaller residual at the new clamp displacement
        first = _residuals(spatula.scene, work, ctl)
        alt = work.copy()
        batch.assemble([req[c].guesses[1] if c in two else None for c in range(B)], alt)
        second = _residuals(spatula.scene, alt, ctl)
        batch.assemble([req[c].guesses[1] if c in two and second[c] < first[c] else None for c in range(B)], work)
    limit = np.array([0 if r is None or r.required else cfg.locate_max_iter for r in req], dtype=np.int64)
    stops = [c for c in np.flatnonzero(asking) if req[c].stop is not None]

    def stop(state) -> list[str]:
        x = state.positions()
        return [req[c].stop(x[batch.nodes[c]]) if c in stops else "" for c in range(B)]
    alone = np.array([r is not None and r.newton_only for r in req])
    res = solver.solve(work, ctl, max_iter=limit if limit.any() else None, copies=asking,
                       stop=stop if stops else None, stop_copies=np.isin(np.arange(B), stops),
                       **({"newton_only": alone} if alone.any() else {}))
    ok = res.copy_converged
    if spent is not None:
        spent[asking] += res.copy_iterations[asking]
    measured = measure_copies(spatula, res.state, ctl, cfg)
    states = batch.split(res.state, [c for c in np.flatnonzero(asking) if ok[c]])
    methods = res.copy_method or [res.method] * B
    out: list = [None] * B
    for c in np.flatnonzero(asking):
        r = req[c]
        if ok[c]:
            P, adhered, front, gap = measured[c]
            out[c] = Row(r.z, P, r.branch, states[c], adhered, front, gap, int(res.copy_iterations[c]),
                         float(res.residual[c]), methods[c], r.attraction)
        elif r.required:
            u = "" if r.z_B is None else f", u = {r.z - r.z_B:.4f} nm from state B"
            out[c] = NotConverged(f"{methods[c]} failed at clamp displacement {r.z:.4f} nm from the initial "
                                  f"clamp height ({r.branch}{u}): {res.copy_reason[c]}")
    return out


def _residuals(scene, state, control) -> np.ndarray:
    """The force measure per copy of ``state`` with the clamps at ``control``'s displacement."""
    st = state.copy()
    scene.apply_constraints(st, control)
    return scene.residual(*scene.evaluate_forces(st, control))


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
        "iterations_all_solves": result.solver_iterations,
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
        start = r.state.to(newton.scene.model.device)
        res, used_exact = newton.solve(start, ctl), 0
        if not res.converged and not newton.exact:
            exact = exact or Newton(newton.scene, tol=newton.tol, max_iter=newton.max_iter, tangent="exact")
            res, used_exact = exact.solve(start, ctl), 1
        if not res.converged:
            raise NotConverged(f"Newton failed at u = {result.u(r):.3f} nm ({r.branch}): {res.message}")
        (R, _), = newton.scene.reactions(res.state, ctl)
        out.append((result.u(r), r.P, float(R[0, 2]),
                    float(np.median(res.rates)) if res.rates and not used_exact else np.nan, used_exact))
    return np.array(out)

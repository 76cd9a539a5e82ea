"""Dynamic relaxation: the main static solver, on the CPU or a GPU.

Pseudo-dynamics M a = g(q) with fictitious 3x3 masses per node and frame bounded by the tangent
(``solvers.masses``, dt = 1): Underwood's scalar Gershgorin masses by default, or
(``masses='blocks'``) block-Jacobi masses, each scaled by its block row's block Gershgorin sum, which
take a group's stiff and soft directions apart (a rod node's axial and shear stiffness) where the
scalar masses weigh every direction by the stiffest. Damped by one of

* ``kinetic``: velocities zeroed at every kinetic-energy peak (Cundall; Barnes),
* ``viscous``: damping 2 omega_R tuned each step to the Rayleigh quotient of the last step
  (Underwood 1983),
* ``fire``: FIRE 2.0 (Guenole et al. 2020) in the mass-weighted metric, semi-implicit Euler.

The iteration loop is captured in a Warp graph with a device-side loop condition
(``wp.capture_while``; on a GPU a CUDA conditional graph), so the host synchronizes only once per
chunk of iterations. The loop steps and evaluates only the copies still moving at the chunk's start
(their DOFs ``ids`` and, through ``Control.run_only``, their stencils' terms), so that a held copy of
a batch costs the loop nothing; the graph is recorded again when that set changes. The stepping
kernels are launched tiled on a GPU, ``block_dim`` = ``REDUCE_BLOCK`` threads per block, and
reduce their per-copy measures and sums per block before one atomic per block and copy
(``kernels.relaxation``): per-DOF atomics onto one per-copy address serialized on a GPU. On the
CPU (``block_dim`` 1) one thread steps the DOFs in turn, summing each copy in registers. A chunk
ends after ``chunk`` iterations or when every copy meets
the stopping rule of ``solvers.convergence`` in the loop:

    max_i |g_i| / F_s (or F_s L_s) <= tol    and    max_i |g_i| s_i / (k_i L_s) <= disp_tol,

k_i = m_i / (safety/4) the Gershgorin stiffness of DOF i (the masses' own bound), s_i = 1 for
nodes and the frame length for frames. The host then applies the same rule, through the same
device function and precision and with the same masses, to the returned state; only that check
decides ``converged``. In the loop a copy whose iterate met the rule is taken back to that very
iterate (kinetic, viscous: the reduction lags one step) and stops, so the host checks the state
the loop accepted; should the host's sum over all static effects still put it just above a
tolerance, the copies move on from there, with halved in-loop tolerances, instead of restarting.
After a full chunk the masses are refreshed from the current tangent (the chunk defaults to the
refresh interval of the kind and method, ``solvers.masses.refresh_interval``); the viscous variant's motion
goes on (a restart from rest at every chunk cost a pad zipping onto the substrate most of its
progress), kinetic damping and FIRE restart from rest (they restart at their own events anyway,
and a kinetic relaxation kept in motion across chunks was seen to lock into a slow cycle). A chunk
that meets a non-finite force or a residual growing by 1e6 is rolled back and repeated from rest
with heavier masses.

The solve gives up, with ``converged == False`` and the reason, where the stopping rule's worst
ratio p = max(r/tol, e/disp_tol) made no new best over the last ``window`` chunks while staying
within STALL_RATIO of the tolerances (stagnation: hovering at what round-off lets the scene
resolve; a p that rises out of that band is a jump under way: past a fold the state lingers
near the fold's ghost, where p dips, before it springs away, and that solve goes on), or
where ln p follows a smooth trend over those chunks that would need more iterations than
``max_iter`` allows (too slow: the explicit scheme needs about sqrt(cond(M^-1 K)) iterations per
e-fold, and slender, nearly inextensible or mixed-stiffness rods make that condition number huge).
A relaxation far from the tolerances whose residual jumps about (a pad sliding and zipping) is not
stopped: it may still settle. Nor is one whose p stands more than TRANSIT times above the best it
has reached: a state kicked out of the decay it was in (the landing of a jump, a pad zipping at a
steady pace, whose smooth, level residual says nothing of when it settles), not a slow decay, whose
p is its best.
"""
from __future__ import annotations

import time

import numpy as np
import warp as wp

from ..kernels.relaxation import relaxation
from ..validation import choice, positive, positive_int
from . import convergence
from .result import NOT_ASKED, SolveResult, copy_mask, joined_reasons
from .masses import DEFAULT as DEFAULT_MASSES, KINDS as MASS_KINDS, FictitiousMasses, refresh_interval

METHODS = ("kinetic", "viscous", "fire")
_BODY = 4  # iterations per loop body (one per reduction slot)
STALL_RATIO = 10.0  # stagnation is judged within this factor of the tolerances
SMOOTH = 0.25  # rms deviation of ln p from its trend below which a decay counts as steady
TRANSIT = 1e3  # p this far above its best: in transit (a jump landing), not a slow decay
WINDOW = 48_000  # iterations over which progress is judged by default (``window`` chunks of ``chunk``)
REDUCE_BLOCK = 128  # threads per block of the stepping kernels on a GPU (their per-block reductions)


class Relaxation:
    """Dynamic relaxation of a ``Scene`` to its static equilibrium (module docstring).

    ``method``: 'viscous' (default), 'kinetic' or 'fire'; ``tol`` and ``disp_tol``: the force and
    displacement measures to reach at every copy (``solvers.convergence``); ``max_iter``:
    iterations per solve; ``chunk``: iterations between host checks and mass refreshes. ``solve(state, control,
    max_iter=None)`` returns a ``SolveResult`` whose ``state`` is an equilibrium only if
    ``converged`` (``require()`` raises ``NotConverged`` otherwise).
    """

    def __init__(self, scene, method: str = "viscous", tol: float | None = None, disp_tol: float | None = None,
                 max_iter: int = 2_000_000, chunk: int | None = None, mass_safety: float = 1.2,
                 max_recoveries: int = 4, fire_dt_max: float | None = None, window: int | None = None,
                 masses: str = DEFAULT_MASSES):
        """``tol``: on the force measure, ``disp_tol``: on the displacement measure (both relative,
        ``solvers.convergence``); left out, each is its default (1e-8, 1e-12) or, where the scene's
        round-off floor does not allow that, 8 x the floor. The tolerances used are in
        ``self.tolerances`` and in every result. ``window``: chunks over which progress is judged
        (left out: ``WINDOW`` iterations' worth). ``masses``: 'diagonal' (scalar Gershgorin masses)
        or 'blocks' (3x3 block-Jacobi masses), ``solvers.masses``; ``chunk`` left out is the
        refresh interval of the kind and method (``solvers.masses.refresh_interval``)."""
        self.scene = scene
        self.method = choice("method", method, METHODS)
        self.tolerances = convergence.tolerances(scene, tol, disp_tol)
        self.tol = self.tolerances.force
        self.max_iter = positive_int("max_iter", max_iter, _BODY)
        self.mass_kind = choice("masses", masses, MASS_KINDS)
        if chunk is None:
            chunk = refresh_interval(self.mass_kind, keeps_motion=self.method == "viscous")
        self.chunk = positive_int("chunk", chunk, _BODY)
        self.window = positive_int("window (chunks)", max(1, WINDOW // self.chunk) if window is None else window)
        self.mass_safety = float(positive("mass_safety", mass_safety))
        if self.mass_safety < 1.0:
            raise ValueError(f"mass_safety must be >= 1 (stability bound); got {mass_safety!r}")
        self.max_recoveries = int(max_recoveries)
        # FIRE restarts from rest with a gradient step dt^2 M^-1 g, stable iff dt^2 lambda_max < 2;
        # the Gershgorin masses bound lambda_max by 4/safety, hence dt_max = sqrt(safety/2).
        self.fire_dt_max = float(fire_dt_max) if fire_dt_max else float(np.sqrt(self.mass_safety / 2.0))
        self.fire_dt_start = 0.5 * self.fire_dt_max
        # threads per block of the stepping kernels, whose per-copy sums and maxima are reduced in
        # the block before one atomic per copy (kernels.relaxation): a block on a GPU; 1 on the CPU,
        # where one thread steps every DOF in turn (the serial kernels: the per-DOF accumulation in
        # DOF order); set it before the first solve, which captures the loop
        self.block_dim = 1 if wp.get_device(scene.model.device).is_cpu else REDUCE_BLOCK
        self._graph = None
        self._setup()

    # ------------------------------------------------------------------ buffers
    def _setup(self):
        sc, m = self.scene, self.scene.model
        t, dev, dtype = m.types, m.device, m.dtype
        K = self._k = relaxation(dtype)
        self.st = sc.state()
        self.ctl = sc.control()
        self._default_ctl = sc.control()  # activations a given control lacks take their defaults
        z3 = lambda n: wp.zeros(n, dtype=t.vec3, device=dev)  # noqa: E731
        self.f, self.tau, self.f_const, self.tau_const = z3(m.n_nodes), z3(m.n_frames), z3(m.n_nodes), z3(m.n_frames)
        self.f_prev, self.tau_prev = z3(m.n_nodes), z3(m.n_frames)
        a = self._fields = K.Fields()  # the stepping kernels' arrays
        a.x, a.v, a.f, a.f_const, a.f_prev = self.st.x, self.st.v, self.f, self.f_const, self.f_prev
        a.q, a.w, a.tau, a.tau_const, a.tau_prev = self.st.q, self.st.w, self.tau, self.tau_const, self.tau_prev
        self.masses = FictitiousMasses(sc, self.mass_kind)
        self.dofs = convergence.dofs(sc, self.masses.stiff, self.masses.mass, self.masses.inv_mass)
        s = K.Slots()
        B = m.n_copies
        for name in ("ke", "res", "disp", "aux0", "aux1", "aux2"):
            setattr(s, name, wp.zeros((4, B), dtype=dtype, device=dev))
        s.flag = wp.zeros((4, B), dtype=wp.int32, device=dev)
        s.valid = wp.zeros((4, B), dtype=wp.int32, device=dev)
        s.frozen = wp.zeros((2, B), dtype=wp.int32, device=dev)
        s.tol = wp.zeros(B, dtype=K.vec2, device=dev)
        s.unconverged = wp.zeros(4, dtype=wp.int32, device=dev)
        s.bad = wp.zeros(B, dtype=wp.int32, device=dev)
        s.bad_any = wp.zeros(1, dtype=wp.int32, device=dev)
        s.hold = wp.zeros(B, dtype=wp.int32, device=dev)
        s.iters = wp.zeros(B, dtype=wp.int32, device=dev)
        s.status = wp.zeros(B, dtype=wp.int32, device=dev)
        s.damp = wp.zeros(B, dtype=K.vec2, device=dev)
        self.slots = s
        self.ctl.hold = s.hold  # held copies' forces are skipped in the loop (zero outside it)
        # the host's checks evaluate every copy: the same arrays, without the loop's running set
        self._ctl_all = self.ctl.for_copies(None)
        self._ids = None  # the DOFs of the running copies, for the loop recorded in self._graph
        fs = K.Fire()
        for name in ("dt", "alpha", "dt_old", "mix"):
            setattr(fs, name, wp.zeros(B, dtype=dtype, device=dev))
        for name in ("n_pos", "uphill", "it"):
            setattr(fs, name, wp.zeros(B, dtype=wp.int32, device=dev))
        fs.dt_max, fs.dt_min = dtype(self.fire_dt_max), dtype(0.02 * self.fire_dt_max)
        fs.alpha_start, fs.n_delay = dtype(0.25), 20
        self.fire = fs
        self.it = wp.zeros(1, dtype=wp.int32, device=dev)
        self.cond = wp.zeros(1, dtype=wp.int32, device=dev)
        self._dynamic = [e for e in sc.effects if not e.constant]
        self._constant = [e for e in sc.effects if e.constant]

    # ------------------------------------------------------------------ one loop body
    def _iteration(self, slot: int):
        m, K, st, dev = self.scene.model, self._k, self.st, self.scene.model.device
        for e in self._dynamic:
            e.apply(st, self.ctl, self.f, self.tau)
        ids = self._ids
        n = ids.shape[0]
        one = m.dtype(1.0)
        bd = self.block_dim
        wp.launch(K.copy_start, dim=m.n_copies, device=dev,
                  inputs=[self.dofs, self.slots, slot, one, int(self.method == "viscous")])
        tiled, serial = K.step[self.method]
        args = [self.dofs, self.slots, ids, slot, one, self._fields]
        if bd == 1:  # one thread steps the DOFs in turn (module docstring)
            wp.launch(serial, dim=1, device=dev, inputs=args)
        else:  # the reductions go per block
            wp.launch_tiled(tiled, dim=[-(-n // bd)], block_dim=bd, device=dev, inputs=args)
        if self.method == "fire":
            wp.launch(K.fire_control, dim=m.n_copies, device=dev, inputs=[self.slots, self.fire, slot])
            wp.launch(K.fire_update, dim=n, device=dev, inputs=[self.dofs, self.slots, ids, slot, self.fire,
                                                                 self._fields])

    def _body(self):
        for slot in range(_BODY):
            self._iteration(slot)
        wp.launch(self._k.control, dim=1, device=self.scene.model.device,
                  inputs=[self.slots, _BODY - 1, _BODY, self.chunk, self.it, self.cond])

    def _run(self, running: np.ndarray) -> None:
        """The loop steps and evaluates the copies ``running`` only (a boolean mask per copy): their
        DOFs (``ids``) and, through the loop's control, their stencils' terms; a held copy costs
        nothing. A new set is recorded again at the next chunk."""
        if self._ids is not None and np.array_equal(running, self.ctl.running):
            return
        m = self.scene.model
        dofs = np.concatenate([np.flatnonzero(running[m.host["node_copy"]]),
                               m.n_nodes + np.flatnonzero(running[m.host["frame_copy"]])]).astype(np.int32)
        self._graph = None  # its launches hold the last set's lists
        self.ctl.run_only(running)
        self._ids = wp.array(dofs, dtype=wp.int32, device=m.device)

    def _run_chunk(self):
        """Up to ``chunk`` iterations in the device loop; returns the number done."""
        self.it.zero_()
        self.cond.fill_(1)
        if self._graph is None:
            self._body()  # one eager body loads every kernel of the loop before the capture
            done = self.it.numpy()[0]
            with wp.ScopedCapture(device=self.scene.model.device) as cap:
                wp.capture_while(self.cond, self._body)
            self._graph = cap.graph
            self.it.fill_(int(done))
            self.cond.fill_(1)
        wp.capture_launch(self._graph)
        return int(self.it.numpy()[0])

    # ------------------------------------------------------------------ solve
    def _columns(self, arrays, mask, value=0) -> None:
        """Set the per-copy columns ``mask`` of (slot, copy) or (copy,) arrays to ``value``."""
        for a in arrays:
            h = a.numpy()
            h[..., mask] = value
            a.assign(h)

    def _reset_dynamics(self, mask):
        """Copies ``mask`` restart from rest: their slots, velocities and FIRE controls cleared."""
        s, fs, m = self.slots, self.fire, self.scene.model
        self._columns([s.ke, s.res, s.disp, s.aux0, s.aux1, s.aux2, s.flag, s.valid, s.frozen, s.bad, fs.n_pos,
                       fs.uphill, fs.it, fs.mix], mask)
        self._columns([fs.dt, fs.dt_old], mask, self.fire_dt_start)
        self._columns([fs.alpha], mask, 0.25)
        nodes, frames = mask[m.host["node_copy"]], mask[m.host["frame_copy"]]
        for a, on in ((self.st.v, nodes), (self.f_prev, nodes), (self.st.w, frames), (self.tau_prev, frames)):
            h = a.numpy()
            h[on] = 0.0
            a.assign(h)
        s.unconverged.zero_()
        s.bad_any.zero_()
        wp.copy(self.f, self.f_const)
        wp.copy(self.tau, self.tau_const)

    def _kinetic_energy(self, copies: np.ndarray) -> float:
        """1/2 sum v.M v over nodes and frames with the fictitious masses, over the copies ``copies`` (a
        boolean mask: those that moved in the last chunk; a held copy keeps the velocity it stopped
        with, which is not motion)."""
        return self.masses.kinetic_energy(self.st.v, self.st.w, copies)

    def _masses(self, safety: np.ndarray, mask: np.ndarray) -> None:
        """Fictitious masses of the copies ``mask`` from the tangent at the current state, with
        the margins ``safety`` (per copy; ``solvers.masses``), and the measures' stiffness k_i."""
        ctl = self._ctl_all if mask.all() else self.ctl.for_copies(mask)
        self.masses.refresh(self.st, ctl, safety, mask)

    def _measures(self):
        """(force, displacement) measures per copy at the current state, with the current masses."""
        f, tau = self.scene.evaluate_forces(self.st, self._ctl_all)
        return convergence.evaluate(self.scene, self.dofs, f, tau)

    def _progress(self, force, disp) -> np.ndarray:
        """The stopping rule's worst ratio per copy: <= 1 when converged."""
        t = self.tolerances
        return np.maximum(np.asarray(force) / t.force, np.asarray(disp) / t.displacement)

    def _gives_up(self, marks, max_iter: int) -> str:
        """Reason to stop early, or '': ``marks`` holds (iterations, progress ratio p) after each
        chunk (p <= 1: converged); judged over the last ``window`` chunks. Stagnation: no new best p
        while p stays within STALL_RATIO of the tolerances (hovering at what round-off lets this
        scene resolve; a p that left that band, a state springing away from the ghost of a fold it
        passed, a jump, is not hovering). Too slow: ln p smooth (within SMOOTH of a straight line
        in the iterations: a steady decay, unlike a pad sliding and zipping, whose residual jumps by
        orders of magnitude) and that line, extrapolated, not reaching p = 1 within ``max_iter``;
        never while p stands more than TRANSIT times above its best (a jump's landing in progress,
        e.g. a pad zipping smoothly on a coarse mesh)."""
        w = self.window
        if len(marks) <= w:
            return ""
        its = np.array([it for it, _ in marks], dtype=float)
        ps = np.array([p for _, p in marks])
        span = int(its[-1] - its[-w - 1])
        if ps[-w:].min() >= ps[:-w].min() and ps[-w - 1:].max() <= STALL_RATIO:
            return (f"stagnated: no progress in the last {w} chunks ({span} iterations) within a factor "
                    f"{ps[:-w].min():.3g} of the tolerances ({self.tolerances}); they may lie below what "
                    "round-off lets this scene resolve")
        if ps[-1] > TRANSIT * ps.min():
            return ""  # in transit, far above the best p reached: not a decay that the trend could judge
        x, y = its[-w - 1:], np.log(ps[-w - 1:])
        slope, intercept = np.polyfit(x, y, 1)
        if np.std(y - (slope * x + intercept)) > SMOOTH:
            return ""
        if slope < 0 and its[-1] + y[-1] / -slope <= max_iter:
            return ""
        trend = (f"falls too slowly: about {y[-1] / -slope:.3g} more iterations, beyond max_iter = {max_iter}"
                 if slope < 0 else "is not falling")
        head = (f"over the last {span} iterations the worst ratio to the tolerances ({self.tolerances}), "
                f"{ps[-1]:.3g}, {trend}")
        if ps[-1] <= STALL_RATIO:
            return f"stagnated near the tolerances: {head}; they may lie below what this scene resolves"
        return (f"too slow: {head}; explicit relaxation needs ~sqrt(cond(M^-1 K)) iterations per e-fold, large "
                "for slender, nearly inextensible or mixed-stiffness rods: use Newton")

    def _limits(self, max_iter, B: int) -> np.ndarray:
        """Per copy iteration limits from None (the solver's), one limit, or one per copy (0: the
        solver's)."""
        if max_iter is None:
            return np.full(B, self.max_iter, dtype=np.int64)
        if np.ndim(max_iter) == 0:
            return np.full(B, positive_int("max_iter", max_iter, _BODY), dtype=np.int64)
        a = np.asarray(max_iter)
        if a.shape != (B,) or a.dtype.kind not in "iu" or np.any((a != 0) & (a < _BODY)):
            raise ValueError(f"max_iter must be None, an integer >= {_BODY} or one per copy, shape ({B},), each "
                             f">= {_BODY} or 0 (the solver's limit); got {max_iter!r}")
        return np.where(a == 0, self.max_iter, a).astype(np.int64)

    def solve(self, state, control, progress=None, max_iter=None, copies=None, stop=None,
              stop_copies=None) -> SolveResult:
        """Relax ``state`` (not modified) under ``control``; returns a result with a new state.
        ``progress``: optional callable(iterations, residual) called after each chunk;
        ``max_iter``: this solve's iteration limit, one for all copies or one per copy (0: the
        solver's own; default: the solver's for all); ``copies``: a
        boolean mask of the copies to solve (default all; the others are held where they are);
        ``stop``: optional callable(state) -> one reason per copy, asked after each chunk in which
        some copy did not converge: a copy's non-empty reason ends its solve there, not converged,
        with that reason (a caller that only needs to know where a relaxation is heading);
        ``stop_copies``: a boolean mask of the copies ``stop`` speaks for (default all): it is
        asked only while one of them is still running, and its reasons for the others are ignored.

        Every copy is solved on its own: a converged copy stops moving, and one that fails (the
        iteration limit, no progress, non-finite forces after ``max_recoveries`` restarts with
        heavier masses) stops with its reason, while the others go on; each copy's iterates do not
        depend on the other copies of the batch (``SolveResult.copy_*``)."""
        t0 = time.perf_counter()
        sc, m = self.scene, self.scene.model
        B = m.n_copies
        max_iter = self._limits(max_iter, B)
        todo = copy_mask(copies, B)
        stoppable = copy_mask(stop_copies, B)
        self.st.assign(state)
        self.ctl.assign(self._default_ctl)
        self.ctl.assign(control)
        sc.apply_constraints(self.st, self.ctl)
        self.f_const.zero_()
        self.tau_const.zero_()
        for e in self._constant:
            e.apply(self.st, self._ctl_all, self.f_const, self.tau_const)
        safety = np.full(B, self.mass_safety)
        self._masses(safety, np.ones(B, dtype=bool))
        self._reset_dynamics(np.ones(B, dtype=bool))
        in_loop = np.column_stack(np.broadcast_arrays(self.tolerances.force, self.tolerances.displacement,
                                                      np.zeros(B))[:2]).astype(float)
        self.slots.tol.assign(in_loop.astype(m.types.np))
        self.slots.iters.zero_()
        res, disp = self._measures()
        converged = todo & self.tolerances.met(res, disp)
        active = todo & ~converged
        reason = ["" if todo[c] else NOT_ASKED for c in range(B)]
        total, recoveries = np.zeros(B, dtype=np.int64), np.zeros(B, dtype=np.int64)
        last = res.copy()
        history, kinetic = [float(res[todo].max())], [0.0]
        marks = [[(0, p)] for p in self._progress(res, disp)]
        backup = self.st.copy()
        while active.any():
            over = active & (total >= max_iter)
            for c in np.flatnonzero(over):
                reason[c] = f"iteration limit {max_iter[c]} reached"
            active &= ~over
            if not active.any():
                break
            self.slots.hold.assign((~active).astype(np.int32))
            self._run(active)
            start_res = np.maximum(last, self.tol)
            before = self.slots.iters.numpy().astype(np.int64)
            self._run_chunk()
            self.slots.hold.zero_()  # the host's checks evaluate every copy
            total += np.where(active, self.slots.iters.numpy() - before, 0)
            res, disp = self._measures()
            bad = active & ((self.slots.bad.numpy() != 0) | ~np.isfinite(res) | (res > 1e6 * start_res))
            stopped = self.slots.frozen.numpy()[(_BODY - 1) % 2] != 0  # stopped in the loop at a met iterate
            good = active & ~bad
            for c in np.flatnonzero(bad & (recoveries >= self.max_recoveries)):
                reason[c] = ("non-finite or diverging forces; masses raised %d times without recovery"
                             % recoveries[c])
            active &= ~(bad & (recoveries >= self.max_recoveries))
            retry = bad & active
            if retry.any():  # rolled back, restarted from rest with heavier masses
                recoveries[retry] += 1
                safety[retry] *= 4.0
                self.st.assign_copies(backup, m, retry)
                res, disp = self._measures()
                self._masses(safety, retry)
                self._reset_dynamics(retry)
            if not good.any():
                continue
            last = np.where(good, res, last)
            history.append(float(res[good].max()))
            kinetic.append(self._kinetic_energy(good))
            p = self._progress(res, disp)
            met = good & self.tolerances.met(res, disp)
            converged |= met
            active &= ~met
            backup.assign_copies(self.st, m, good)
            if progress is not None:
                progress(int(total[todo].max()), float(res[good].max()))
            asked = stop(self.st) if stop is not None and (good & active & stoppable).any() else None
            for c in np.flatnonzero(good & active):
                marks[c].append((int(total[c]), float(p[c])))
                reason[c] = self._gives_up(marks[c], int(max_iter[c])) or \
                    (asked[c] if asked is not None and stoppable[c] else "")
                if reason[c]:
                    active[c] = False
            full = good & active & ~stopped
            if full.any():  # a full chunk: masses from the current tangent
                self._masses(safety, full)
                if self.method != "viscous":
                    self._reset_dynamics(full)
            again = good & active & stopped
            if again.any():
                # the copy stopped at an iterate the in-loop check accepted, which the host's
                # evaluation of all static effects (another summation order) puts just above a
                # tolerance: it moves on from there with a stricter in-loop check
                in_loop[again] *= 0.5
                self.slots.tol.assign(in_loop.astype(m.types.np))
                self._columns([self.slots.frozen, self.slots.valid], again)
        return SolveResult(converged=bool(converged[todo].all()), iterations=int(total[todo].max()), residual=res,
                           method=f"relax-{self.method}", message=joined_reasons(reason, todo), history=history,
                           kinetic_energy=kinetic, wall_s=time.perf_counter() - t0, state=self.st.copy(),
                           displacement_residual=disp, tolerances=self.tolerances, copy_converged=converged,
                           copy_iterations=total, copy_reason=reason)

"""Dynamic relaxation: the main static solver, on the CPU or a GPU.

Pseudo-dynamics M a = g(q) with fictitious masses from a Gershgorin bound of the tangent
(``solvers.tangent.gershgorin_masses``, dt = 1), damped by one of

* ``kinetic``: velocities zeroed at every kinetic-energy peak (Cundall; Barnes),
* ``viscous``: damping 2 omega_R tuned each step to the Rayleigh quotient of the last step
  (Underwood 1983),
* ``fire``: FIRE 2.0 (Guenole et al. 2020) in the mass-weighted metric, semi-implicit Euler.

The iteration loop is captured once in a Warp graph with a device-side loop condition
(``wp.capture_while``; on a GPU a CUDA conditional graph), so the host synchronizes only once per
chunk of iterations. Per chunk the masses are refreshed from the current tangent; a chunk that
meets a non-finite force or a residual growing by 1e6 is rolled back and repeated with heavier
masses. Convergence is checked on the returned state itself: the residual measure of the scene
(``Scene.residual``) at or below ``tol`` for every copy.
"""
from __future__ import annotations

import time

import numpy as np
import warp as wp

from ..kernels.relaxation import relaxation
from ..validation import choice, positive, positive_int
from .result import SolveResult
from .tangent import gershgorin_masses

METHODS = ("kinetic", "viscous", "fire")
_BODY = 4  # iterations per loop body (one per reduction slot)


class Relaxation:
    """Dynamic relaxation of a ``Scene`` to its static equilibrium (module docstring).

    ``method``: 'viscous' (default), 'kinetic' or 'fire'; ``tol``: the scene's dimensionless residual
    to reach at every copy (relative to ``force_scale`` nN and ``force_scale * length_scale`` aJ;
    at least twice the scene's round-off floor); ``max_iter``: iterations per solve; ``chunk``:
    iterations between host checks. ``solve(state, control, max_iter=None)`` returns a
    ``SolveResult`` whose ``state`` is an equilibrium only if ``converged`` (``require()`` raises
    ``NotConverged`` otherwise).
    """

    def __init__(self, scene, method: str = "viscous", tol: float = 1e-8, max_iter: int = 2_000_000,
                 chunk: int = 4000, mass_safety: float = 1.2, max_recoveries: int = 4,
                 fire_dt_max: float | None = None):
        self.scene = scene
        self.method = choice("method", method, METHODS)
        self.tol = float(positive("tol (relative residual)", tol))
        floor = scene.roundoff_floor()
        if self.tol < 2.0 * floor:
            raise ValueError(f"tol = {tol:g} is below twice the round-off floor of this scene in "
                             f"{scene.model.dtype.__name__} ({floor:.2e}); it could never be reached")
        self.max_iter = positive_int("max_iter", max_iter, _BODY)
        self.chunk = positive_int("chunk", chunk, _BODY)
        self.mass_safety = float(positive("mass_safety", mass_safety))
        if self.mass_safety < 1.0:
            raise ValueError(f"mass_safety must be >= 1 (stability bound); got {mass_safety!r}")
        self.max_recoveries = int(max_recoveries)
        # FIRE restarts from rest with a gradient step dt^2 M^-1 g, stable iff dt^2 lambda_max < 2;
        # the Gershgorin masses bound lambda_max by 4/safety, hence dt_max = sqrt(safety/2).
        self.fire_dt_max = float(fire_dt_max) if fire_dt_max else float(np.sqrt(self.mass_safety / 2.0))
        self.fire_dt_start = 0.5 * self.fire_dt_max
        self._graph = None
        self._setup()

    # ------------------------------------------------------------------ buffers
    def _setup(self):
        sc, m = self.scene, self.scene.model
        t, dev, dtype = m.types, m.device, m.dtype
        K = self._k = relaxation(dtype)
        self.st = m.state()
        self.ctl = m.control()
        z3 = lambda n: wp.zeros(n, dtype=t.vec3, device=dev)  # noqa: E731
        self.f, self.tau, self.f_const, self.tau_const = z3(m.n_nodes), z3(m.n_frames), z3(m.n_nodes), z3(m.n_frames)
        self.f_prev, self.tau_prev = z3(m.n_nodes), z3(m.n_frames)
        d = K.Dofs()
        d.n_nodes, d.n_copies = m.n_nodes, m.n_copies
        d.node_free = wp.array(sc.node_free, dtype=wp.int32, device=dev)
        d.frame_free = wp.array(sc.frame_free, dtype=wp.int32, device=dev)
        d.node_copy, d.frame_copy = m.node_copy, m.frame_copy
        d.node_mass = wp.ones(m.n_nodes, dtype=dtype, device=dev)
        d.frame_mass = wp.ones(m.n_frames, dtype=dtype, device=dev)
        d.inv_force_scale = dtype(1.0 / sc.force_scale)
        d.inv_moment_scale = dtype(1.0 / (sc.force_scale * sc.length_scale))
        self.dofs = d
        s = K.Slots()
        B = m.n_copies
        for name in ("ke", "res", "aux0", "aux1", "aux2"):
            setattr(s, name, wp.zeros((4, B), dtype=dtype, device=dev))
        s.flag = wp.zeros((4, B), dtype=wp.int32, device=dev)
        s.unconverged = wp.zeros(4, dtype=wp.int32, device=dev)
        s.bad = wp.zeros(B, dtype=wp.int32, device=dev)
        s.bad_any = wp.zeros(1, dtype=wp.int32, device=dev)
        self.slots = s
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
        n = m.n_nodes + m.n_frames
        tol, one = m.dtype(self.tol), m.dtype(1.0)
        if self.method == "kinetic":
            wp.launch(K.kinetic_step, dim=n, device=dev, inputs=[self.dofs, self.slots, slot, tol, one, st.x, st.v, self.f,
                                                                  self.f_const, st.q, st.w, self.tau, self.tau_const])
        elif self.method == "viscous":
            wp.launch(K.viscous_step, dim=n, device=dev,
                      inputs=[self.dofs, self.slots, slot, tol, one, st.x, st.v, self.f, self.f_const, self.f_prev,
                              st.q, st.w, self.tau, self.tau_const, self.tau_prev])
        else:
            wp.launch(K.fire_reduce, dim=n, device=dev, inputs=[self.dofs, self.slots, slot, tol, st.v, self.f, st.w, self.tau])
            wp.launch(K.fire_control, dim=m.n_copies, device=dev, inputs=[self.slots, self.fire, slot])
            wp.launch(K.fire_update, dim=n, device=dev, inputs=[self.dofs, self.fire, st.x, st.v, self.f, self.f_const,
                                                                 st.q, st.w, self.tau, self.tau_const])

    def _body(self):
        for slot in range(_BODY):
            self._iteration(slot)
        wp.launch(self._k.control, dim=1, device=self.scene.model.device,
                  inputs=[self.slots, _BODY - 1, _BODY, self.chunk, self.it, self.cond])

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
    def _reset_dynamics(self):
        s, fs, m = self.slots, self.fire, self.scene.model
        for a in (s.ke, s.res, s.aux0, s.aux1, s.aux2, s.flag, s.unconverged, s.bad, s.bad_any, self.st.v, self.st.w,
                  self.f_prev, self.tau_prev, fs.n_pos, fs.uphill, fs.it, fs.mix):
            a.zero_()
        fs.dt.fill_(m.dtype(self.fire_dt_start))
        fs.dt_old.fill_(m.dtype(self.fire_dt_start))
        fs.alpha.fill_(m.dtype(0.25))
        wp.copy(self.f, self.f_const)
        wp.copy(self.tau, self.tau_const)

    def _kinetic_energy(self) -> float:
        """1/2 sum m v.v + 1/2 sum J w.w with the fictitious masses (all copies)."""
        d = self.dofs
        v2 = np.sum(self.st.v.numpy().reshape(-1, 3) ** 2, axis=1)
        w2 = np.sum(self.st.w.numpy().reshape(-1, 3) ** 2, axis=1)
        return 0.5 * float(d.node_mass.numpy() @ v2 + d.frame_mass.numpy() @ w2)

    def _residual_here(self):
        f, tau = self.scene.evaluate_forces(self.st, self.ctl)
        return self.scene.residual(f, tau)

    def solve(self, state, control, progress=None, max_iter: int | None = None) -> SolveResult:
        """Relax ``state`` (not modified) under ``control``; returns a result with a new state.
        ``progress``: optional callable(iterations, residual) called after each chunk;
        ``max_iter``: this solve's iteration limit (default: the solver's)."""
        max_iter = self.max_iter if max_iter is None else positive_int("max_iter", max_iter, _BODY)
        t0 = time.perf_counter()
        sc = self.scene
        self.st.assign(state)
        wp.copy(self.ctl.displacement, control.displacement)
        wp.copy(self.ctl.load_factor, control.load_factor)
        sc.apply_constraints(self.st, self.ctl)
        self.f_const.zero_()
        self.tau_const.zero_()
        for e in self._constant:
            e.apply(self.st, self.ctl, self.f_const, self.tau_const)
        safety = self.mass_safety
        gershgorin_masses(sc, self.st, self.dofs.node_mass, self.dofs.frame_mass, safety)
        self._reset_dynamics()
        res = self._residual_here()
        history, total, recoveries, message = [float(res.max())], 0, 0, ""
        kinetic = [0.0]
        converged = bool(np.all(res <= self.tol))
        backup = self.st.copy()
        while not converged:
            if total >= max_iter:
                message = f"iteration limit {max_iter} reached"
                break
            start_res = max(history[-1], self.tol)
            total += self._run_chunk()
            bad = bool(self.slots.bad_any.numpy()[0])
            res = self._residual_here()
            if bad or not np.all(np.isfinite(res)) or res.max() > 1e6 * start_res:
                if recoveries >= self.max_recoveries:
                    message = "non-finite or diverging forces; masses raised %d times without recovery" % recoveries
                    break
                recoveries += 1
                safety *= 4.0
                self.st.assign(backup)
                res = self._residual_here()
            else:
                history.append(float(res.max()))
                kinetic.append(self._kinetic_energy())
                converged = bool(np.all(res <= self.tol))
                backup.assign(self.st)
                if progress is not None:
                    progress(total, float(res.max()))
            if not converged:
                gershgorin_masses(sc, self.st, self.dofs.node_mass, self.dofs.frame_mass, safety)
                self._reset_dynamics()
        return SolveResult(converged=converged, iterations=total, residual=res, method=f"relax-{self.method}",
                           message=message, history=history, kinetic_energy=kinetic, wall_s=time.perf_counter() - t0,
                           state=self.st.copy())

"""PyElastica reference for the cantilever benchmark (CPU): the same problem as
``warpgecko.cantilever`` solved by PyElastica's damped explicit dynamics.

Problem. A straight rod of length L along +x from the origin, ``n_elements`` elements, solid
circular section of diameter d, Young's modulus E, shear modulus G = E / (2 (1 + nu)); node 0 and
the director of element 0 are fixed (``OneEndFixedBC``); a dead force F on the last node
(``EndpointForces``, ramped linearly from 0 to F over ``ramp_up_time``). d1 = normal = +z, as in
warpgecko. Units: nm, nN, GPa (= nN/nm^2), aJ (= nN nm); time in ns, so that the density is in
nN ns^2 / nm^4 (1 nN ns^2/nm^4 = 1e21 kg/m^3).

Two measurements:

* ``step_throughput``: cost of one ``PositionVerlet`` step of the damped rod (forces, clamp,
  damper; the same system ``time_to_tip`` integrates), after 200 warm-up steps so that numba
  compilation is excluded; best of ``repeats`` timed runs of ``n_steps`` steps, reported as
  ns per element-step and us per step.
* ``time_to_tip``: wall time (set-up and compilation excluded) of damped dynamics from the
  straight rod until the tip node is within ``tol * L`` of a given target (our Newton solution)
  and is not just passing through it: at two consecutive checks the tip error is below
  ``tol * L``, the tip speed divided by omega1 is below ``tol * L``, and the load ramp is over.
  ``static_tip`` runs the same dynamics to PyElastica's own equilibrium (no target).

Choices.

* Density: rho = 1.3e-6 nN ns^2/nm^4 (1300 kg/m^3, beta-keratin). It is fictitious (only the
  statics matter) and drops out of every step count: dt scales with sqrt(rho) and omega1 with
  1/sqrt(rho); only ``sim_time`` (ns) depends on it.
* Time step: dt = cfl * dx / c with c = sqrt(E / rho) the bar-wave speed and dx = L / n. The
  highest axial mode of the lumped chain (nodal mass rho A dx, spring EA / dx) has frequency
  2 c / dx, so Verlet needs dt < dx / c; the bending (rho I dx against EI / dx) and torsion
  modes give the same or a looser bound, and shear-rotation (kGA against rho I) gives
  dt < ~0.8 d / c, looser while dx < d. Measured with PyElastica 1.0.0 on this problem
  (loaded, lightly damped): n = 50 stable at cfl = 0.9, blown up at 1.0 and 1.2; n = 336 still
  bounded after 4000 steps at 0.95, blown up at 1.0. Default cfl = 0.8 (~20 % margin).
  PyElastica's own examples use a fixed dt = 0.01 dx in their units, which is no stability
  statement.
* Rotational inertia: for fine meshes of this thick rod (d / dx >~ 30) PyElastica's
  semi-discrete equations are unstable near the loaded equilibrium whatever dt: at n = 336 with
  the true rotational inertia rho I dx, an in-plane angular-velocity mode (omega about d2, in
  the interior elements) grows by ~3x per 2 ns after the rod has nearly settled and the run
  blows up at ~55-77 ns for cfl = 0.8, 0.6, 0.4 and 0.2 alike, and also with gamma = 3 omega1.
  (Presumably a flutter of the discretization's non-conservative terms, e.g. the averaged
  kappa x tau couple; not investigated further.) n = 50, 100 and 200 are stable as they are.
  Multiplying the element mass moments of inertia by s (fictitious, like rho: the statics do
  not change) removes it: n = 336 converges with s = 3, 3.36 and 10 and n = 2000 with s = 20
  and 100 (same tip to 2e-6 L), while s = 0.1 blows up at once (rotational dt limit). Default
  ``rotational_inertia_scale`` s = max(1, d / (10 dx)): 1 up to n = 100, 3.36 at n = 336, 20 at
  n = 2000 for the default rod. Rotary inertia is a small part of the first mode's inertia
  (s I / (A L^2) = 0.0125 at s = 20), so the relaxation time hardly changes.
* Damping: ``AnalyticalLinearDamper`` with ``uniform_damping_constant`` gamma (1/ns): every step
  multiplies the node velocities and the element angular velocities by exp(-gamma dt), i.e. the
  force -gamma m v (and -gamma J omega), unconditionally stable. A mode of frequency w obeys
  q'' + gamma q' + w^2 q = 0, critically damped at gamma = 2 w. Default gamma = 2 omega1 with
  omega1 = 1.8751^2 sqrt(EI / (rho A L^4)) the first (linear, Euler-Bernoulli) cantilever
  frequency: the slowest mode is then critically damped and every higher mode decays at rate
  gamma / 2 = omega1 as well. ``damping=`` overrides gamma (1/ns); ``omega1(...)`` gives omega1.
  Measured at n = 50, P L^2/EI = 5 (tip within 1e-4 L of PyElastica's own equilibrium), in
  steps to convergence: gamma/omega1 = 1: 13230, 1.5: 9330, 2: 7160, 2.6: 5280, 3: 4740,
  3.4: 6800, 4: 8820 (n = 336: 48460 at 2, 33900 at 3). The optimum near 3 omega1 is
  presumably the critical damping of the *loaded* rod, whose deflected first mode is stiffer
  than the straight rod's; 2 omega1 (no tuning to the load) costs ~1.5x its steps.
* Load ramp: default ``ramp_up_time`` = 1 / omega1 (a sixth of the first period), long enough
  for the rod not to be kicked into its higher modes, short against the relaxation time.
* Shear coefficient: PyElastica's ``straight_rod`` uses alpha_c = 27/28 for the shear stiffness
  alpha_c G A whatever nu (Kaneko 1975's best fit for nu = 0.5); warpgecko uses Cowper's
  k = 6 (1 + nu) / (7 + 6 nu) for the circle (0.878 for nu = 0.2). ``shear_coefficient="cowper"``
  (the default) overwrites PyElastica's shear matrix with k G A so that both codes solve the
  same continuum problem; ``"pyelastica"`` keeps 27/28; a number sets k. (This shifts the tip
  by ~3e-4 L for the default problem.)
* Clamp: PyElastica fixes element 0's director, so its bending starts at node 1 (its first
  Voronoi hinge); warpgecko clamps the section at node 0 through a half-hinge boundary frame.
  They differ by O(1/n) at finite n.

How close PyElastica gets to warpgecko (default problem, P L^2/EI = 5, Cowper shear in both):
|tip_PyElastica - tip_warpgecko| / L = 1.31e-2 (n = 50), 5.94e-3 (100), 1.05e-3 (336),
9.3e-4 (2000), PyElastica's tip from its own converged dynamics, warpgecko's from Newton.
warpgecko's tip moves by 3e-6 L from n = 336 to 2000, while PyElastica's moves by 1.7e-3 L
and passes it: (611.64, -717.49) nm at 336, (610.51, -718.81) at 2000 against warpgecko's
(611.39, -718.50). Extrapolated in 1/n PyElastica's limit is near (610.3, -719.1), ~1.2e-3 L
from warpgecko's, so the two do not solve quite the same continuum problem: they differ at the
order of the axial strain P / EA = 3e-3, where extensible Cosserat models may legitimately differ
(PyElastica divides the bending couples by the cubed Voronoi dilatation; a likely, unverified
cause). Hence ``time_to_tip`` against warpgecko's tip with tol = 1e-4 never converges at any n;
give it PyElastica's own equilibrium at the same n (``static_tip``), or compare with
warpgecko's only at tol >~ 2e-3.

PyElastica 1.0.0's ``do_step``/``extend_stepper_interface`` path imports ``warning`` (a bug), so
the stepper's instance method ``step(system, time, dt)`` is used. ``elastica`` is imported
lazily: it is the optional 'bench' extra (``pip install -e ".[bench]"``).

Run as a script, it compares the two codes on one cantilever and writes DIR/pyelastica_reference.json:

    python scenarios/pyelastica_reference.py --out out/pyelastica --elements 50
"""
from __future__ import annotations

import importlib.util
import math
import sys
import time as _time
from dataclasses import dataclass
from typing import Any

import numpy as np

BETA1 = 1.8751040687119611  # first root of 1 + cos(b) cosh(b) = 0 (clamped-free beam)
RHO = 1.3e-6  # nN ns^2 / nm^4 (= 1300 kg/m^3)
CFL = 0.8


@dataclass
class Problem:
    """Derived constants of the cantilever (nm, nN, GPa, ns)."""

    n_elements: int
    length: float
    d: float
    E: float
    nu: float
    tip_force: np.ndarray
    rho: float
    shear_k: float  # shear coefficient used

    @property
    def G(self) -> float:
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def A(self) -> float:
        return math.pi * self.d**2 / 4.0

    @property
    def I(self) -> float:
        return math.pi * self.d**4 / 64.0

    @property
    def EI(self) -> float:
        return self.E * self.I

    @property
    def dx(self) -> float:
        return self.length / self.n_elements

    @property
    def wave_speed(self) -> float:
        """Bar-wave speed sqrt(E / rho), nm/ns."""
        return math.sqrt(self.E / self.rho)

    @property
    def omega1(self) -> float:
        """First cantilever bending frequency (rad/ns), Euler-Bernoulli, linear."""
        return BETA1**2 * math.sqrt(self.EI / (self.rho * self.A * self.length**4))


def omega1(length: float = 1000.0, d: float = 100.0, E: float = 2.0, rho: float = RHO) -> float:
    """First (linear) cantilever bending frequency, rad/ns."""
    return problem(4, length=length, d=d, E=E, rho=rho).omega1


def cowper_circle(nu: float) -> float:
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def _shear_k(shear_coefficient, nu: float) -> float:
    if shear_coefficient == "cowper":
        return cowper_circle(nu)
    if shear_coefficient == "pyelastica":
        return 27.0 / 28.0
    k = float(shear_coefficient)
    if not (math.isfinite(k) and k > 0):
        raise ValueError(f"shear_coefficient must be 'cowper', 'pyelastica' or a number > 0; got {shear_coefficient!r}")
    return k


def problem(n_elements: int, length: float = 1000.0, d: float = 100.0, E: float = 2.0, nu: float = 0.2,
            tip_force=(0.0, 0.0, -49.0), rho: float = RHO, shear_coefficient="cowper") -> Problem:
    n = int(n_elements)
    if n < 4 or n != n_elements:
        raise ValueError(f"n_elements must be an integer >= 4 (PyElastica needs > 3); got {n_elements!r}")
    for name, v in (("length", length), ("d", d), ("E", E), ("rho", rho)):
        if not (math.isfinite(float(v)) and float(v) > 0):
            raise ValueError(f"{name} must be > 0; got {v!r}")
    if not (-1.0 < float(nu) <= 0.5):
        raise ValueError(f"nu must be in (-1, 0.5]; got {nu!r}")
    F = np.asarray(tip_force, dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(F)):
        raise ValueError(f"tip_force must be finite; got {tip_force!r}")
    return Problem(n, float(length), float(d), float(E), float(nu), F, float(rho), _shear_k(shear_coefficient, float(nu)))


def default_rotational_inertia_scale(p: Problem) -> float:
    """max(1, d / (10 dx)): 1 up to n = 100 for the default rod, 3.36 at n = 336, 20 at n = 2000."""
    return max(1.0, p.d / (10.0 * p.dx))


class Reference:
    """A finalized PyElastica simulation of the cantilever: ``sim``, ``rod``, ``stepper``, ``dt``,
    ``gamma`` (1/ns), ``ramp_up_time`` (ns) and the current time ``t`` (ns)."""

    def __init__(self, prob: Problem, cfl: float = CFL, damping: float | None = None,
                 ramp_up_time: float | None = None, rotational_inertia_scale: float | None = None):
        import elastica as ea

        class _Sim(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
            pass

        if not (0 < cfl):
            raise ValueError(f"cfl must be > 0; got {cfl!r}")
        self.problem = p = prob
        self.dt = float(cfl * p.dx / p.wave_speed)
        self.gamma = float(2.0 * p.omega1 if damping is None else damping)
        self.ramp_up_time = float(1.0 / p.omega1 if ramp_up_time is None else ramp_up_time)
        self.rotational_inertia_scale = float(default_rotational_inertia_scale(p) if rotational_inertia_scale is None
                                              else rotational_inertia_scale)
        if not (self.rotational_inertia_scale > 0.0 and math.isfinite(self.rotational_inertia_scale)):
            raise ValueError(f"rotational_inertia_scale must be > 0; got {rotational_inertia_scale!r}")
        if self.gamma < 0 or self.ramp_up_time <= 0:
            raise ValueError("damping must be >= 0 and ramp_up_time > 0")
        sim = _Sim()
        rod = ea.CosseratRod.straight_rod(
            p.n_elements, np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]),
            p.length, p.d / 2.0, p.rho, youngs_modulus=p.E, shear_modulus=p.G)
        # shear stiffness k G A (PyElastica sets 27/28 G A); the axial entry E A stays
        rod.shear_matrix[0, 0, :] = p.shear_k * p.G * p.A
        rod.shear_matrix[1, 1, :] = p.shear_k * p.G * p.A
        # fictitious rotational inertia (statics unchanged); see the module docstring
        rod.mass_second_moment_of_inertia *= self.rotational_inertia_scale
        rod.inv_mass_second_moment_of_inertia /= self.rotational_inertia_scale
        sim.append(rod)
        sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,))
        sim.add_forcing_to(rod).using(ea.EndpointForces, np.zeros(3), p.tip_force.copy(),
                                      ramp_up_time=self.ramp_up_time)
        if self.gamma > 0:
            sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=self.gamma, time_step=self.dt)
        sim.finalize()
        self.sim, self.rod, self.stepper = sim, rod, ea.PositionVerlet()
        self.t = 0.0
        self.steps = 0

    def advance(self, n_steps: int) -> None:
        step, sim, dt, t = self.stepper.step, self.sim, self.dt, self.t
        for _ in range(int(n_steps)):
            t = step(sim, t, dt)
        self.t = float(t)
        self.steps += int(n_steps)

    def tip(self) -> np.ndarray:
        return np.array(self.rod.position_collection[:, -1])

    def tip_velocity(self) -> np.ndarray:
        return np.array(self.rod.velocity_collection[:, -1])


def build(n_elements: int, *, cfl: float = CFL, damping: float | None = None, ramp_up_time: float | None = None,
          rotational_inertia_scale: float | None = None, **problem_kw: Any) -> Reference:
    """``Reference`` for ``problem(n_elements, **problem_kw)``."""
    return Reference(problem(n_elements, **problem_kw), cfl=cfl, damping=damping, ramp_up_time=ramp_up_time,
                     rotational_inertia_scale=rotational_inertia_scale)


_WARM = False


def _warm_numba() -> None:
    """Compile (or load from numba's cache) PyElastica's kernels on a tiny rod; the kernels do not
    specialise on the rod size."""
    global _WARM
    if not _WARM:
        build(8, tip_force=(0.0, 0.0, -1.0)).advance(20)
        _WARM = True


def step_throughput(n_elements: int, length: float = 1000.0, d: float = 100.0, E: float = 2.0, nu: float = 0.2,
                    tip_force=(0.0, 0.0, -49.0), n_steps: int = 2000, warmup_steps: int = 200, repeats: int = 3,
                    **kw: Any) -> dict:
    """Wall time of ``PositionVerlet`` steps of the damped, clamped, loaded rod after
    ``warmup_steps`` steps; best of ``repeats`` runs of ``n_steps`` (the machine may be shared)."""
    ref = build(n_elements, length=length, d=d, E=E, nu=nu, tip_force=tip_force, **kw)
    ref.advance(warmup_steps)
    runs = []
    for _ in range(max(1, int(repeats))):
        t0 = _time.perf_counter()
        ref.advance(n_steps)
        runs.append(_time.perf_counter() - t0)
    best = min(runs)
    return {
        "ns_per_element_step": best / (n_steps * ref.problem.n_elements) * 1e9,
        "us_per_step": best / n_steps * 1e6,
        "us_per_step_runs": [r / n_steps * 1e6 for r in runs],
        "n_elements": ref.problem.n_elements,
        "n_steps": int(n_steps),
        "dt": ref.dt,
        "damping_constant": ref.gamma,
        "rotational_inertia_scale": ref.rotational_inertia_scale,
    }


def _relax(ref: Reference, target, tol: float, max_wall_s: float, check_every: int, max_steps: int | None,
           consecutive: int = 2) -> dict:
    """Step until ``consecutive`` checks in a row (``check_every`` steps apart) pass: load ramp
    over, tip speed / omega1 < tol L and, with a target, |tip - target| < tol L; or until
    ``max_wall_s`` / ``max_steps``, or divergence (tip non-finite, |tip| > 3 L or tip speed /
    omega1 > 3 L)."""
    p = ref.problem
    L, w1 = p.length, p.omega1
    tgt = None if target is None else np.asarray(target, dtype=np.float64).reshape(3)
    passes = 0
    t0 = _time.perf_counter()
    converged, diverged, wall = False, False, 0.0
    while True:
        ref.advance(check_every)
        tip = ref.tip()
        speed = float(np.linalg.norm(ref.tip_velocity()))
        if not (np.all(np.isfinite(tip)) and np.linalg.norm(tip) < 3.0 * L and speed / w1 < 3.0 * L):
            diverged = True  # blown up (dt too large, or the instability of the docstring)
            wall = _time.perf_counter() - t0
            break
        ok = ref.t >= ref.ramp_up_time and speed / w1 < tol * L
        if tgt is not None:
            ok = ok and float(np.linalg.norm(tip - tgt)) < tol * L
        passes = passes + 1 if ok else 0
        wall = _time.perf_counter() - t0
        if passes >= consecutive:
            converged = True
            break
        if wall > max_wall_s or (max_steps is not None and ref.steps >= max_steps):
            break
    tip = ref.tip()
    out = {
        "converged": converged,
        "diverged": diverged,
        "wall_s": wall,
        "steps": ref.steps,
        "sim_time": ref.t,
        "tip": tip.tolist(),
        "tip_speed": float(np.linalg.norm(ref.tip_velocity())),
        "damping_constant": ref.gamma,
        "dt": ref.dt,
        "omega1": w1,
        "ramp_up_time": ref.ramp_up_time,
        "check_every": int(check_every),
        "rotational_inertia_scale": ref.rotational_inertia_scale,
        "n_elements": p.n_elements,
        "shear_coefficient": p.shear_k,
    }
    if tgt is not None:
        out["tip_error_rel"] = float(np.linalg.norm(tip - tgt)) / L
    return out


def time_to_tip(n_elements: int, target_tip, tol: float = 1e-4, length: float = 1000.0, d: float = 100.0,
                E: float = 2.0, nu: float = 0.2, tip_force=(0.0, 0.0, -49.0), damping: float | None = None,
                max_wall_s: float = 600.0, check_every: int = 10, max_steps: int | None = None, **kw: Any) -> dict:
    """Wall time (s, set-up and numba compilation excluded) of damped dynamics from the straight rod
    until the tip node stays within ``tol * length`` of ``target_tip`` (nm): two consecutive checks,
    ``check_every`` steps apart, with the tip error and the tip speed / omega1 below tol * length,
    after the load ramp. A check copies two 3-vectors (a few us), under 2 % of 10 steps (each
    >= ~30 us). ``damping`` overrides gamma = 2 omega1 (1/ns); other keywords go to ``build``
    (cfl, ramp_up_time, rotational_inertia_scale, rho, shear_coefficient).

    PyElastica's converged tip differs from warpgecko's Newton tip by ~1e-3 L even at n = 2000
    (module docstring), so with warpgecko's tip as the target, tol = 1e-4 is never met; pass
    ``static_tip(n)["tip"]`` for a timing, or use tol >~ 2e-3."""
    _warm_numba()
    t0 = _time.perf_counter()
    ref = build(n_elements, length=length, d=d, E=E, nu=nu, tip_force=tip_force, damping=damping, **kw)
    setup = _time.perf_counter() - t0
    out = _relax(ref, target_tip, float(tol), float(max_wall_s), max(1, int(check_every)), max_steps)
    out["setup_s"] = setup
    out["target_tip"] = np.asarray(target_tip, dtype=np.float64).reshape(3).tolist()
    out["tol"] = float(tol)
    return out


def static_tip(n_elements: int, tol: float = 1e-9, length: float = 1000.0, d: float = 100.0, E: float = 2.0,
               nu: float = 0.2, tip_force=(0.0, 0.0, -49.0), damping: float | None = None,
               max_wall_s: float = 600.0, check_every: int = 10, **kw: Any) -> dict:
    """PyElastica's own equilibrium: the same damped dynamics until the tip speed / omega1 stays
    below ``tol * length`` (the remaining tip motion in a critically damped mode is about that)."""
    _warm_numba()
    ref = build(n_elements, length=length, d=d, E=E, nu=nu, tip_force=tip_force, damping=damping, **kw)
    return _relax(ref, None, float(tol), float(max_wall_s), max(1, int(check_every)), None)


def warpgecko_tip(n_elements: int, length: float = 1000.0, d: float = 100.0, E: float = 2.0, nu: float = 0.2,
                  tip_force=(0.0, 0.0, -49.0), load_steps: int = 5) -> np.ndarray:
    """warpgecko's Newton equilibrium of the same problem (tip node, nm), followed in
    ``load_steps`` equal load steps; for comparisons."""
    from warpgecko import Newton
    from warpgecko.cantilever import cantilever
    from warpgecko.protocol import follow
    from warpgecko.sections import Material, Section

    c = cantilever(n_elements, length=length, tip_force=tip_force, section=Section.circle(d, nu),
                   material=Material(E, nu))
    steps = follow(Newton(c.scene), c.scene.state(), c.scene.control(), np.linspace(0, 1, load_steps + 1)[1:])
    return np.asarray(steps[-1].state.positions()[c.tip_nodes[0]], dtype=np.float64)


def parser():
    from warpgecko.io import cli

    ap = cli.parser(__doc__.split("Problem.")[0] + "\n\n" + __doc__.split("\n\n")[-1])
    cli.add_common(ap, record=False, progress=False, device_flag=False)
    ap.add_argument("--elements", type=cli.positive(int, "--elements"), default=50, help="rod elements")
    ap.add_argument("--load", type=cli.positive(float, "--load"), default=5.0,
                    help="the dead tip load as P L^2 / EI (dimensionless), L = 1000 nm, d = 100 nm, E = 2 GPa")
    ap.add_argument("--tol", type=cli.positive(float, "--tol"), default=1e-7,
                    help="PyElastica's equilibrium: tip speed / omega1 below tol L (static_tip)")
    ap.add_argument("--max-wall-s", type=cli.positive(float, "--max-wall-s"), default=600.0,
                    help="give up PyElastica's damped dynamics after this wall time, s")
    return ap


def main(argv=None) -> int:
    """PyElastica's equilibrium tip and step cost beside warpgecko's Newton tip, for one cantilever."""
    from warpgecko.io import cli

    ap = parser()
    args = ap.parse_args(argv)
    cli.check_out(ap, args.out)
    if importlib.util.find_spec("elastica") is None:
        ap.error("this comparison needs PyElastica, which is not installed: pip install -e \".[bench]\"")
    cli.start_warp(args.verbose)
    from warpgecko.io.outputs import environment, staged_output, write_json

    EI = 2.0 * math.pi * 100.0**4 / 64.0
    force = (0.0, 0.0, -args.load * EI / 1000.0**2)
    own = static_tip(args.elements, tol=args.tol, tip_force=force, max_wall_s=args.max_wall_s)
    ours = warpgecko_tip(args.elements, tip_force=force)
    out = {"elements": args.elements, "tip_force_nN": force, "pyelastica": own, "warpgecko_tip_nm": ours,
           "tip_difference_rel": float(np.linalg.norm(np.asarray(own["tip"]) - ours) / 1000.0),
           "step_throughput": step_throughput(args.elements, tip_force=force), "environment": environment("cpu")}
    with staged_output(args.out, "scenarios/pyelastica_reference.py") as tmp:
        write_json(tmp / "pyelastica_reference.json", out)
    print(f"PyElastica tip ({'converged' if own.get('converged') else 'NOT converged'}): {np.round(own['tip'], 3)} nm")
    print(f"warpgecko tip (Newton):        {np.round(ours, 3)} nm")
    print(f"|difference| / L = {out['tip_difference_rel']:.2e}   -> {args.out}")
    return 0


if __name__ == "__main__":
    from warpgecko.io import cli

    sys.exit(cli.run(main))

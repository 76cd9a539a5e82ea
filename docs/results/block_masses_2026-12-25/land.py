"""Session script, kept with its results: the solve of tests/test_convergence.py's jump landing with each mass kind, and the Newton error estimate and distance of its state.
   python docs/results/block_masses_2026-12-25/land.py"""
import sys, numpy as np, warp as wp
wp.config.quiet = True
sys.path.insert(0, "tests")
from test_convergence import DATA
from warpgecko.effects.adhesion import ATTRACTION
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import SpatulaParams, build_spatula
from warpgecko.solvers.route import route_settings, solver_route
from warpgecko.solvers.newton import Newton
d = np.load(DATA / "spatula_jump_start.npz")
for kind in ("diagonal", "blocks"):
    settings = spatula_settings("fast", solver="relax", masses=kind)
    p = SpatulaParams(A_H=float(d["A_H"]), E=float(d["E"]), n_pad=settings["n_pad"], n_shaft=settings["n_shaft"])
    sp = build_spatula([p], device="cpu")
    relax = solver_route(sp.scene, **route_settings(settings))
    state, ctl = sp.scene.state(), sp.scene.control()
    state.x.assign(d["x"]); state.q.assign(d["q"])
    ctl.set_displacement(d["u"][None, :]); ctl.set_activation(ATTRACTION, float(d["attraction"]))
    res = relax.solve(state, ctl)
    ref = Newton(sp.scene).solve(res.state, ctl)
    est = Newton(sp.scene).error_estimate(res.state, ctl).max()
    dist = np.abs(res.state.positions() - ref.state.positions()).max()
    print(kind, res.converged, res.iterations, "est", est, "dist to Newton nm", dist, "res", res.residual, res.displacement_residual)

"""Session script, kept with its results: FIRE on the suite's 45-degree bend (16 elements) with each mass kind, with its mixing (alpha_start 0.25, the default) and without (0); iterations and the residual per chunk.
   python docs/results/block_masses_2026-12-25/fire_mixing.py"""
import sys, numpy as np, warp as wp
wp.config.quiet = True
sys.path.insert(0, "tests")
from test_convergence import bend45
from warpgecko.solvers.relaxation import Relaxation
scene, t = bend45(16); m = scene.model
for kind in ("diagonal", "blocks"):
  for a0 in (0.25, 0.0):
    r = Relaxation(scene, method="fire", tol=1e-8, masses=kind, chunk=4000, max_iter=80000)
    r.fire.alpha_start = m.dtype(a0)
    orig = r._reset_dynamics
    def rd(mask, orig=orig, r=r, a0=a0):
        orig(mask); r._columns([r.fire.alpha], mask, a0)
    r._reset_dynamics = rd
    res = r.solve(m.state(), m.control())
    print(kind, a0, res.converged, res.iterations, " ".join(f"{h:.1e}" for h in res.history[:12]))

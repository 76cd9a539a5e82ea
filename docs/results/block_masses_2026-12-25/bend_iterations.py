"""Session script, kept with its results: relaxation of the suite's 45-degree bend (tests/test_convergence.py) by each method with each mass kind; iterations.
   python docs/results/block_masses_2026-12-25/bend_iterations.py"""
import sys, numpy as np, warp as wp
wp.config.quiet = True
sys.path.insert(0, "tests")
from test_convergence import bend45
from warpgecko.solvers.relaxation import Relaxation
for n in (16, 32):
    scene, t = bend45(n); m = scene.model
    for method in ("fire", "viscous", "kinetic"):
        for kind, chunk in (("diagonal", 4000), ("blocks", 4000), ("blocks", 500)):
            res = Relaxation(scene, method=method, tol=1e-8, masses=kind, chunk=chunk, max_iter=400000).solve(m.state(), m.control())
            print(n, method, kind, chunk, res.converged, res.iterations, len(res.history), res.message[:60])

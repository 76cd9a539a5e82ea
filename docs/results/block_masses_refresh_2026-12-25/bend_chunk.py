"""Session script, kept with its results: the suite's 45-degree bend (tests/test_convergence.py, 16 and 32
elements) by viscous and kinetic damping, with the diagonal masses at their default chunk and the block
masses at theirs (None), at 1000 and at 4000; iterations.
    python docs/results/block_masses_refresh_2026-12-25/bend_chunk.py"""
import sys
import warp as wp
wp.config.quiet = True
sys.path.insert(0, "tests")
from test_convergence import bend45
from warpgecko.solvers.relaxation import Relaxation
for n in (16, 32):
    scene, t = bend45(n); m = scene.model
    for method in ("viscous", "kinetic"):
        for kind, chunk in (("diagonal", None), ("blocks", None), ("blocks", 1000), ("blocks", 4000)):
            r = Relaxation(scene, method=method, tol=1e-8, masses=kind, chunk=chunk, max_iter=400000)
            res = r.solve(m.state(), m.control())
            print(n, method, kind, r.chunk, res.converged, res.iterations, res.message[:60], flush=True)

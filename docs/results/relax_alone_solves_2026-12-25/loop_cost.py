"""Session script, kept with its results: the per-iteration cost of the captured relaxation loop on the
paper's spatula (300 + 35), whichever warpgecko is first on the path (PYTHONPATH=TREE): the clamp
lowered 9 nm, 40 000 iterations at an unreachable tolerance (3e-9). Run alternately for the tree of
4f0cbea (issue 12's baseline; `git archive 4f0cbea`, with warpgecko/kernels -> ../kernels) and main.
   PYTHONPATH=TREE python loop_cost.py NAME"""
import sys, time
import warp as wp
wp.config.quiet = True
import warpgecko
try:
    from warpgecko.spatula import build_spatula, SpatulaParams  # the tree of 2026-12-16
except ImportError:
    from warpgecko.gecko.spatula import build_spatula, SpatulaParams
from warpgecko.solvers.relaxation import Relaxation
sp = build_spatula(SpatulaParams(), device="cpu")
r = Relaxation(sp.scene, tol=3e-9, max_iter=40000, chunk=4000)
ctl = sp.scene.control() if hasattr(sp.scene, "control") else sp.scene.model.control()
ctl.set_displacement((0.0, 0.0, -9.0))
r.solve(sp.scene.state(), ctl, max_iter=8000)  # load and capture
t = time.perf_counter()
res = r.solve(sp.scene.state(), ctl)
wall = time.perf_counter() - t
print(sys.argv[1], warpgecko.__file__, res.iterations, "%.2f us/it" % (1e6 * wall / res.iterations), res.message[:60])

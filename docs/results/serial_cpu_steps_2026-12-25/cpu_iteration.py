"""Session script, kept with its results: the CPU time of a captured relaxation iteration on the
paper's spatula (clamp at Z nm, tolerances zeroed so that every chunk runs whole), with all effects
and with each alone (OPT=3 in the environment: Warp's CPU kernels at -O3):
    [OPT=3] python docs/results/block_masses_refresh_2026-12-25/cpu_iteration.py Z"""
import time, sys, numpy as np
import warp as wp
wp.config.quiet = True
import os
if os.environ.get("OPT"):
    wp.config.optimization_level = int(os.environ["OPT"])
wp.init()
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import build_spatula, SpatulaParams
from warpgecko.solvers.route import route_settings, solver_route
s = spatula_settings("default", solver="relax")
p = SpatulaParams().with_(n_pad=s["n_pad"], n_shaft=s["n_shaft"])
sp = build_spatula(p, device="cpu")
r = solver_route(sp.scene, **route_settings(s))
r = getattr(r, "relax", r)
print("chunk", r.chunk)
def setup():
    r.st.assign(sp.scene.state())
    r.ctl.displacement.assign(np.array([[0.0, 0.0, float(sys.argv[1])]]))
    sp.scene.apply_constraints(r.st, r.ctl)
    r._masses(np.full(1, r.mass_safety), np.ones(1, bool))
    r._run(np.ones(1, bool))
    r.slots.hold.zero_(); r.slots.frozen.zero_(); r.slots.valid.zero_()
    r.slots.tol.zero_()  # never converges: full chunks
def timed(label, n=20):
    setup(); r._graph = None
    r._run_chunk()
    t = time.perf_counter(); its = 0
    for k in range(n): its += r._run_chunk()
    print(f"{label}: {1e6 * (time.perf_counter() - t) / its:.1f} us/it over {its}", flush=True)
full = list(r._dynamic)
timed("all")
for e in full:
    r._dynamic = [e]; timed(type(e).__name__ + " only")
r._dynamic = []; timed("no effects")
r._dynamic = full; timed("all again")

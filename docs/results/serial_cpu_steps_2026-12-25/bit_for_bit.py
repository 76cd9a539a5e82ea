"""Session script, kept with its results: final positions and iterations of a 30 + 6 spatula at -30 nm
by kinetic, viscous and FIRE relaxation, alone and in a batch of two, saved to NPZ; run on two trees
and compare the files (np.array_equal per entry).
    python docs/results/serial_cpu_steps_2026-12-25/bit_for_bit.py OUT.npz"""
import sys, numpy as np, warp as wp
wp.config.quiet = True
from warpgecko.gecko.spatula import build_spatula, SpatulaParams
from warpgecko.solvers.relaxation import Relaxation
out = {}
for batch in (False, True):
    ps = [SpatulaParams(n_pad=30, n_shaft=6)] if not batch else [SpatulaParams(n_pad=30, n_shaft=6), SpatulaParams(n_pad=30, n_shaft=6, E=3.0)]
    sp = build_spatula(ps if batch else ps[0], device="cpu")
    ctl = sp.scene.control(); ctl.set_displacement((0.0, 0.0, -30.0))
    for method in ("kinetic", "viscous", "fire"):
        r = Relaxation(sp.scene, method=method, tol=1e-7)
        res = r.solve(sp.scene.state(), ctl)
        key = f"{method}_{'batch' if batch else 'one'}"
        out[key] = res.state.positions()
        out[key + "_its"] = np.array(res.copy_iterations)
        print(key, res.converged, res.copy_iterations, flush=True)
np.savez(sys.argv[1], **out)

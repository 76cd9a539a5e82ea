"""Session script, kept with its results: the free paper spatula relaxed to a clamp displacement of -5 nm (its approach and first touch) with the kinds given; progress per chunk and the masses' eigenvalues.
   python docs/results/block_masses_2026-12-25/approach_iterations.py diagonal blocks"""
import sys, time, numpy as np
import warp as wp; wp.config.quiet = True
from warpgecko.gecko.spatula import SpatulaParams, build_spatula
from warpgecko.solvers.relaxation import Relaxation
p = SpatulaParams()
sp = build_spatula(p, device="cpu")
for kind in sys.argv[1:]:
    st = sp.scene.state(); ctl = sp.scene.control()
    ctl.set_displacement((0.0, 0.0, -5.0))
    r = Relaxation(sp.scene, tol=1e-6, masses=kind, chunk=4000)
    marks = []
    orig = r._progress
    def prog(f, d, orig=orig):
        p = orig(f, d); marks.append((float(np.max(f)) / r.tolerances.force, float(np.max(d)) / r.tolerances.displacement)); return p
    r._progress = prog
    orig_m = r._masses
    def ms(safety, mask, orig_m=orig_m):
        orig_m(safety, mask); 
        if safety.max() > 1.2: print("  safety", safety)
    r._masses = ms
    res = r.solve(st, ctl)
    print(kind, res.converged, res.iterations, " ".join(f"({a:.1e},{b:.1e})" for a, b in marks[:40]))
    M = r.masses.mass.numpy(); N = sp.model.n_nodes
    print("  node mass eig (first pad node, mid shaft)", np.linalg.eigvalsh(M[0]), np.linalg.eigvalsh(M[N//2]))
    print("  frame mass eig", np.linalg.eigvalsh(M[N]), np.linalg.eigvalsh(M[N + N//2]))

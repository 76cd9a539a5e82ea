"""Session script, kept with its results: six steps of the default route's curve relaxed from the step before's equilibrium with each mass kind (tol 1e-6); iterations.
   python docs/results/block_masses_2026-12-25/steps_iterations.py"""
import time
exec(open("docs/results/block_masses_2026-12-25/spectra_diagonal.py").read().split("sc = scenes[-1].scene")[0])
from warpgecko.solvers.relaxation import Relaxation
sc = scenes[-1].scene; m = sc.model
free, _ = free_dofs(sc)
solvers = {k: Relaxation(sc, tol=1e-6, masses=k) for k in ("diagonal", "blocks")}
for i in [20, 48, 120, 195, 244, 300]:
    st, _ = caps[i]; _, ctl = caps[i + 1]
    out = []
    for k, r in solvers.items():
        t = time.perf_counter(); res = r.solve(st, ctl)
        out.append(f"{k}: {res.converged} {res.iterations} its {time.perf_counter()-t:.2f} s")
    z = float(ctl.displacement.numpy()[0, 2])
    print(i, f"z {z:.2f}", " | ".join(out))

"""Session script, kept with its results: relaxation alone on the paper's spatula (the scenario's
own main, ``--solver relax``) with every relaxation solve logged: the clamp displacement it solved
at (nm from the initial clamp height), its iterations, whether it converged and its reason.
   python docs/results/relax_alone_solves_2026-12-25/log_solves.py OUTDIR
Writes OUTDIR/solves.csv and the scenario's own files in OUTDIR/run."""
import csv, os, sys, time
sys.path.insert(0, "scenarios")
out = sys.argv[1]
os.makedirs(out, exist_ok=True)
import spatula_pulloff as scenario
from warpgecko.solvers.relaxation import Relaxation

log = []
_orig = Relaxation.solve
def _logged(self, state, control, *a, **k):
    t = time.perf_counter()
    res = _orig(self, state, control, *a, **k)
    z = float(control.displacement.numpy()[0, 2])
    log.append({"z_nm": z, "iterations": int(res.copy_iterations[0]), "converged": bool(res.copy_converged[0]),
                "wall_s": time.perf_counter() - t, "reason": res.copy_reason[0][:80]})
    return res
Relaxation.solve = _logged
rc = scenario.main(["--out", f"{out}/run", "--device", "cpu", "--solver", "relax", "--quiet"])
with open(f"{out}/solves.csv", "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(log[0]))
    w.writeheader()
    w.writerows(log)
print("rc", rc, "solves", len(log), "iterations", sum(r["iterations"] for r in log))

"""Variant 40 alone (fast, relaxation alone, CPU): one line per relaxation solve (session script)."""
import os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../scenarios"))
from bench_spatula_batch import variants
from warpgecko.gecko.spatula_batch import run_batch
from warpgecko.solvers import relaxation as R
orig = R.Relaxation.solve
n = [0]
def solve(self, state, control, *a, **k):
    z = float(control.displacement.numpy()[0, 2])
    res = orig(self, state, control, *a, **k)
    n[0] += 1
    print(f"{n[0]:4d} z {z:10.4f} it {int(res.copy_iterations[0]):7d} conv {bool(res.copy_converged[0])} "
          f"p0 {res.history[0]:.3e} {res.copy_reason[0][:50]}", flush=True)
    return res
R.Relaxation.solve = solve
(one,) = run_batch([variants(41, 0.05, 1)[40]], "fast", device="cpu", progress=False, solver="relax")
print(one["status"], one.get("P_max_nN"), one["reason"][:200])

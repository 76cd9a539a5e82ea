"""Session script, kept with its results: one variant of the batch bench (index I, fast preset) by relaxation alone with the masses KIND, on the CPU.
   python docs/results/block_masses_2026-12-25/v0.py I KIND"""
import sys, time, json
sys.path.insert(0, "scenarios")
import warp as wp; wp.config.quiet = True
from bench_spatula_batch import variants
from warpgecko.gecko.spatula_batch import run_batch
i = int(sys.argv[1]); kind = sys.argv[2]
t = time.perf_counter()
r = run_batch(variants(i + 1, 0.05, 1)[i:], "fast", device="cpu", progress=False, solver="relax", masses=kind)[0]
print(i, kind, f"{time.perf_counter() - t:.1f} s", r.get("status"), r.get("P_max_nN"), r.get("u_jump_to_contact_nm"), r.get("iterations_all_solves"), str(r.get("reason", ""))[:1500])

"""Session script, kept with its results: the batch bench's variants (fast preset, seed 1, cv 0.05) by
relaxation alone on the CPU with the masses KIND and Relaxation's chunk C (the give-up window kept at
48 000 iterations): variant N alone (``one``) or the first N as one batch (``batch``); a line per variant.
    python docs/results/block_masses_refresh_2026-12-25/variants_chunk.py one|batch N KIND C"""
import sys, time
sys.path.insert(0, "scenarios")
import warp as wp; wp.config.quiet = True
from bench_spatula_batch import variants
from warpgecko.gecko.spatula_batch import run_batch
from warpgecko.solvers.relaxation import Relaxation
mode, n, kind, chunk = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
d = list(Relaxation.__init__.__defaults__)
names = Relaxation.__init__.__code__.co_varnames[2:2 + len(d)]
d[names.index("chunk")] = chunk; d[names.index("window")] = 48000 // chunk
Relaxation.__init__.__defaults__ = tuple(d)
first = n if mode == "one" else 0
ps = variants(n + 1, 0.05, 1)[n:] if mode == "one" else variants(n, 0.05, 1)
t = time.perf_counter()
rows = run_batch(ps, "fast", device="cpu", progress=False, solver="relax", masses=kind)
print(mode, n, kind, chunk, f"{time.perf_counter() - t:.1f} s", flush=True)
for i, r in enumerate(rows, start=first):
    print(i, r.get("status"), r.get("P_max_nN"), r.get("u_jump_to_contact_nm"), r.get("iterations_all_solves"),
          str(r.get("reason", ""))[:300], flush=True)

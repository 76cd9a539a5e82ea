"""Session script, kept with its results: the rate at which a batch of spatula pull-offs by relaxation
alone (the `fast` preset, the bench's variants: seed 1, cv 0.05) advances on the device, per B, for a
bounded time each (an alarm ends a size; what it did is kept).
   python3 docs/results/gpu_relax_batch_2026-12-24_late/relax_batch_rate.py OUTDIR DEVICE B:LIMIT_S [B:LIMIT_S ...]
Every relaxation solve is recorded: its end (s from the size's start), wall, loop iterations (the
slowest asked copy's: a batched solve runs until its last copy stops), the asked copies and the sum of
their own iterations. Derived per size: microseconds per loop iteration, copy-iterations per loop
iteration (how many copies a loop iteration advanced on average) and copy-iterations per second."""
import json, os, signal, sys, time
sys.path.insert(0, "scenarios")  # bench_spatula_batch.variants
out, dev = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
import numpy as np
import warp as wp
wp.config.quiet = True
wp.init()
from bench_spatula_batch import variants
from warpgecko.device import resolve_device
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import build_spatula
from warpgecko.gecko.spatula_batch import run_batch
from warpgecko.solvers.route import route_settings, solver_route
from warpgecko.solvers.relaxation import Relaxation

solves, t0 = [], [0.0]
_orig = Relaxation.solve
def _timed(self, state, control, *a, copies=None, **k):
    s = time.perf_counter()
    res = _orig(self, state, control, *a, copies=copies, **k)
    asked = np.ones(len(res.copy_iterations), bool) if copies is None else np.asarray(copies, bool)
    solves.append((time.perf_counter() - t0[0], time.perf_counter() - s, int(res.iterations), int(asked.sum()),
                   int(np.asarray(res.copy_iterations)[asked].sum())))
    return res
Relaxation.solve = _timed
device = resolve_device(dev)
class Stop(Exception): pass
def alarm(*a): raise Stop()
signal.signal(signal.SIGALRM, alarm)
# load every module before any alarm (an alarm inside Warp's module loading spoils later loads)
warm = build_spatula(variants(1, 0.05, 1), device=device)
solver_route(warm.scene, **route_settings(spatula_settings("fast", solver="relax")))
wp.force_load(device)
summary = {"device": str(device), "gpu": os.popen("nvidia-smi --query-gpu=name,driver_version --format=csv,noheader"
                                                  " 2>/dev/null").read().strip(), "warp": wp.__version__, "rows": []}
for spec in sys.argv[3:]:
    B, limit = (int(x) for x in spec.split(":"))
    solves.clear(); done = True; res = None
    signal.alarm(limit); t0[0] = time.perf_counter()
    try:
        res = run_batch(variants(B, 0.05, 1), "fast", device=device, progress=False, solver="relax")
    except Stop:
        done = False
    finally:
        signal.alarm(0)
    wall = time.perf_counter() - t0[0]
    a = np.array(solves, dtype=float).reshape(-1, 5)
    loop, copy_its, solve_wall = a[:, 2].sum(), a[:, 4].sum(), a[:, 1].sum()
    row = {"B": B, "limit_s": limit, "wall_s": wall, "complete": done, "solves": len(a),
           "solve_wall_s": solve_wall, "loop_iterations": int(loop), "copy_iterations": int(copy_its),
           "us_per_loop_iteration": 1e6 * solve_wall / max(loop, 1),
           "copies_advanced_per_loop_iteration": copy_its / max(loop, 1),
           "copy_iterations_per_s": copy_its / wall, "solve_log": a.tolist()}
    if res:
        row["status"] = [r["status"] for r in res]
        row["P_max_nN"] = [r.get("P_max_nN") for r in res]
        row["iterations_all_solves"] = [r.get("iterations_all_solves") for r in res]
    summary["rows"].append(row)
    json.dump(summary, open(f"{out}/relax_batch_rate.json", "w"), indent=1)
    print(f"B={B}: {wall:.1f} s complete={done} solves {len(a)} loop its {int(loop)} copy its {int(copy_its)} "
          f"{row['us_per_loop_iteration']:.1f} us/loop it, {row['copies_advanced_per_loop_iteration']:.2f} copies/it, "
          f"{row['copy_iterations_per_s']:.4g} copy-its/s", flush=True)

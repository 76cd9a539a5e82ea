"""Session script, kept with its results: where a relaxation-alone batch of B spatulas (the `fast`
preset, the bench's variants: seed 1, cv 0.05) spends its time on a GPU.
   python3 docs/results/gpu_relax_batch_2026-12-25_b1024/profile_b1024.py OUTDIR DEVICE B PROFILE_S
1. per kernel: the CUDA time of each launch of 200 eager loop iterations (``wp.timing_begin``), on the
   batch's first state (every copy straight, above the substrate), and the host checks of a chunk
   (``_measures``, ``_masses``) timed with a synchronize;
2. cProfile around ``run_batch`` for PROFILE_S seconds (an alarm ends it; the profile is kept):
   the 40 largest functions by own time and by cumulative time."""
import cProfile, io, json, os, pstats, signal, sys, time
sys.path.insert(0, "scenarios")
out, dev, B, limit = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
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
device = resolve_device(dev)
settings = spatula_settings("fast", solver="relax")
ps = [p.with_(n_pad=settings["n_pad"], n_shaft=settings["n_shaft"]) for p in variants(B, 0.05, 1)]
sp = build_spatula(ps, device=device)
r = solver_route(sp.scene, **route_settings(settings))
wp.force_load(device)
summary = {"device": str(device), "gpu": os.popen("nvidia-smi --query-gpu=name,driver_version --format=csv,noheader"
                                                  " 2>/dev/null").read().strip(), "warp": wp.__version__, "B": B}
r.st.assign(sp.scene.state())
sp.scene.apply_constraints(r.st, r.ctl)
r._run(np.ones(B, dtype=bool))
for s in range(8):
    r._iteration(s % 4)
wp.synchronize()
n_it = 200
wp.timing_begin(cuda_filter=wp.TIMING_ALL)
t = time.perf_counter()
for s in range(n_it):
    r._iteration(s % 4)
wp.synchronize()
wall = time.perf_counter() - t
res = wp.timing_end()
per = {}
for x in res:
    k = x.name
    per.setdefault(k, [0, 0.0])
    per[k][0] += 1
    per[k][1] += x.elapsed
summary["eager_iteration_us"] = 1e6 * wall / n_it
summary["kernels_us_per_iteration"] = {k: 1e3 * v[1] / n_it for k, v in sorted(per.items(), key=lambda kv: -kv[1][1])}
summary["kernels_launches"] = {k: v[0] for k, v in per.items()}
for name, fn in (("_measures", r._measures), ("_masses", lambda: r._masses(np.full(B, 1.2), np.ones(B, bool)))):
    fn(); wp.synchronize()
    t = time.perf_counter()
    for _ in range(5):
        fn()
    wp.synchronize()
    summary[f"host_{name}_ms"] = 1e3 * (time.perf_counter() - t) / 5
print(json.dumps({k: v for k, v in summary.items() if k != "kernels_launches"}, indent=1), flush=True)
json.dump(summary, open(f"{out}/profile_b{B}.json", "w"), indent=1)

class Stop(Exception):
    pass
def alarm(*a):
    raise Stop()
signal.signal(signal.SIGALRM, alarm)
prof = cProfile.Profile()
signal.alarm(limit)
t0 = time.perf_counter()
try:
    prof.enable()
    run_batch(ps, "fast", device=device, progress=False, solver="relax")
except Stop:
    pass
finally:
    prof.disable()
    signal.alarm(0)
summary["profile_wall_s"] = time.perf_counter() - t0
for key in ("tottime", "cumulative"):
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats(key).print_stats(40)
    open(f"{out}/profile_b{B}_{key}.txt", "w").write(s.getvalue())
prof.dump_stats(f"{out}/profile_b{B}.prof")
json.dump(summary, open(f"{out}/profile_b{B}.json", "w"), indent=1)
print("profiled", summary["profile_wall_s"], flush=True)

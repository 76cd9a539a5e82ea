"""Session script, kept with its results: cProfile of spatula_batch.run_batch for each B on the device.
   python3 docs/results/gpu_profiles_2026-12-24_night/profile_batch.py OUTDIR DEVICE B:LIMIT_S [B:LIMIT_S ...]
   (from the repository root; an alarm ends a size after LIMIT_S seconds and keeps its profile)"""
import cProfile, io, json, os, pstats, signal, sys, time
sys.path.insert(0, "scenarios")  # bench_spatula_batch.variants
out, dev = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
import warp as wp
wp.config.quiet = True
wp.init()
from bench_spatula_batch import variants
from warpgecko.gecko.spatula_batch import run_batch
from warpgecko.device import resolve_device
import warpgecko.gecko.spatula_pulloff as spm
print("package:", spm.__file__, flush=True)
_orig, marks = spm.solve_requests, []
def _timed(*a, **k):
    out = _orig(*a, **k); marks.append(time.perf_counter()); return out
spm.solve_requests = _timed
device = resolve_device(dev)
class Stop(Exception): pass
def alarm(*a): raise Stop()
signal.signal(signal.SIGALRM, alarm)
t0 = time.perf_counter(); run_batch(variants(1, 0.05, 1), "fast", device=device, progress=False)
print(f"warm-up {time.perf_counter()-t0:.1f} s", flush=True)
summary = {"device": str(device), "warmup_s": time.perf_counter() - t0, "rows": []}
for spec in sys.argv[3:]:
    B, limit = (int(x) for x in spec.split(":"))
    pr = cProfile.Profile(); res = None; done = True
    marks.clear(); signal.alarm(limit); t0 = time.perf_counter()
    pr.enable()
    try:
        res = run_batch(variants(B, 0.05, 1), "fast", device=device, progress=False)
    except Stop:
        done = False
    finally:
        pr.disable(); signal.alarm(0)
    wall = time.perf_counter() - t0
    pr.dump_stats(f"{out}/B{B}.prof")
    for key in ("tottime", "cumulative"):
        s = io.StringIO(); pstats.Stats(pr, stream=s).sort_stats(key).print_stats(70)
        open(f"{out}/B{B}_{key}.txt", "w").write(s.getvalue())
    row = {"B": B, "wall_s": wall, "complete": done, "round_end_s": [m - t0 for m in marks]}
    if res:
        row["iterations"] = [r.get("iterations_all_solves") for r in res]
        row["status"] = [r["status"] for r in res]
        row["P_max_nN"] = [r.get("P_max_nN") for r in res]
    summary["rows"].append(row)
    json.dump(summary, open(f"{out}/summary.json", "w"), indent=1)
    print(f"B={B}: {wall:.1f} s complete={done}", flush=True)

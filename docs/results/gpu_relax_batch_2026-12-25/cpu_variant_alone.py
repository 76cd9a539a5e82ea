"""Run bench variant I alone on the CPU by relaxation alone (fast preset); session script.

    python cpu_variant_alone.py I OUT.json
"""
import json, os, sys, time
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../scenarios"))
from bench_spatula_batch import variants
from warpgecko.gecko.spatula_batch import run_batch
i = int(sys.argv[1])
p = variants(i + 1, 0.05, 1)[i]
t0 = time.perf_counter()
(one,) = run_batch([p], "fast", device="cpu", progress=False, solver="relax")
out = {"variant": i, "A_H": p.A_H, "E": p.E, "wall_s": time.perf_counter() - t0, "status": one["status"],
       "reason": one["reason"], "P_max_nN": one.get("P_max_nN"), "iterations": one.get("iterations_all_solves")}
print(json.dumps(out, indent=1))
json.dump(out, open(sys.argv[2], "w"), indent=1)

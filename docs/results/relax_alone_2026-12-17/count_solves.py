"""Relaxation alone on a spatula preset with every solver call counted (session measurement)."""
import json, sys, time
import numpy as np
from warpgecko.solvers import relaxation as R
from warpgecko.gecko import multiscale
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import SpatulaParams

calls = {"solves": 0, "iterations": 0}
orig = R.Relaxation.solve
def counted(self, *a, **k):
    res = orig(self, *a, **k)
    calls["solves"] += 1
    calls["iterations"] += int(np.sum(res.copy_iterations))
    return res
R.Relaxation.solve = counted
preset = sys.argv[1]
t0 = time.perf_counter()
run = multiscale.spatula_pulloff(SpatulaParams(), spatula_settings(preset, solver="relax"), device="cpu", progress=False)
s = run.summary
out = {"preset": preset, "wall_s": time.perf_counter() - t0, **calls,
       **{k: s[k] for k in ("P_max_nN", "u_jump_off_nm", "u_jump_to_contact_nm", "H_sp_nm", "n_rows", "iterations_total")}}
print(json.dumps(out, indent=1))
json.dump(out, open(f"/tmp/m/count_{preset}.json", "w"), indent=1)

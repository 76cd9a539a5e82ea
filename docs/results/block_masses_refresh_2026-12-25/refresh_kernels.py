"""Session script, kept with its results: the host time of each launch of 50 block-mass refreshes of
the paper's spatula at rest on the CPU (a wrapper around wp.launch):
    python docs/results/block_masses_refresh_2026-12-25/refresh_kernels.py"""
import time, numpy as np, warp as wp, collections
wp.config.quiet = True
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import build_spatula, SpatulaParams
from warpgecko.solvers.masses import FictitiousMasses
import warp._src.context as C
s = spatula_settings("default", solver="relax")
sp = build_spatula(SpatulaParams().with_(n_pad=s["n_pad"], n_shaft=s["n_shaft"]), device="cpu")
st = sp.scene.state(); ctl = sp.scene.control()
acc = collections.defaultdict(float); cnt = collections.Counter()
orig = C.launch
def timed(kernel, *a, **k):
    t = time.perf_counter(); r = orig(kernel, *a, **k); acc[kernel.key] += time.perf_counter() - t; cnt[kernel.key] += 1; return r
wp.launch = timed
import warpgecko.effects.base as B, warpgecko.solvers.tangent as T, warpgecko.solvers.masses as M
for mod in (B, T, M):
    if hasattr(mod, "wp"): mod.wp.launch = timed
fm = FictitiousMasses(sp.scene, "blocks")
fm.refresh(st, ctl, np.full(1, 1.2), np.ones(1, bool)); acc.clear(); cnt.clear()
for _ in range(50): fm.refresh(st, ctl, np.full(1, 1.2), np.ones(1, bool))
for k, v in sorted(acc.items(), key=lambda kv: -kv[1]): print(f"{1e3 * v / 50:7.3f} ms  x{cnt[k] // 50}  {k}")

"""Session script, kept with its results: the CPU time of one mass refresh (diagonal, blocks) on the
paper's spatula and a profile of the host's per-chunk work (measures, masses, kinetic energy):
    python docs/results/block_masses_refresh_2026-12-25/refresh.py"""
import time, numpy as np, warp as wp
wp.config.quiet = True
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import build_spatula, SpatulaParams
from warpgecko.solvers.route import route_settings, solver_route
from warpgecko.solvers.masses import FictitiousMasses
s = spatula_settings("default", solver="relax")
sp = build_spatula(SpatulaParams().with_(n_pad=s["n_pad"], n_shaft=s["n_shaft"]), device="cpu")
st = sp.scene.state(); ctl = sp.scene.control()
for kind in ("diagonal", "blocks"):
    fm = FictitiousMasses(sp.scene, kind)
    fm.refresh(st, ctl, np.full(1, 1.2), np.ones(1, bool))
    t = time.perf_counter()
    for _ in range(50): fm.refresh(st, ctl, np.full(1, 1.2), np.ones(1, bool))
    print(kind, f"refresh {1e3 * (time.perf_counter() - t) / 50:.2f} ms")
r = solver_route(sp.scene, masses="blocks", **{k: v for k, v in route_settings(s).items() if k != "masses"})
r.st.assign(st)
import cProfile, pstats
pr = cProfile.Profile(); pr.enable()
for _ in range(50):
    r._measures(); r._masses(np.full(1, 1.2), np.ones(1, bool)); r._kinetic_energy(np.ones(1, bool))
pr.disable()
pstats.Stats(pr).sort_stats("cumulative").print_stats(25)

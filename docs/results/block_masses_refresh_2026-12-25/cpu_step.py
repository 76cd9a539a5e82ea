"""Session script, kept with its results: the CPU time of one recorded launch of the viscous stepping
kernel on the paper's spatula (clamp at -60 nm), for its nodes and for all its DOFs:
    python docs/results/block_masses_refresh_2026-12-25/cpu_step.py"""
import time, numpy as np
import warp as wp
wp.config.quiet = True
wp.init()
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import build_spatula, SpatulaParams
from warpgecko.solvers.route import route_settings, solver_route
s = spatula_settings("default", solver="relax")
sp = build_spatula(SpatulaParams().with_(n_pad=s["n_pad"], n_shaft=s["n_shaft"]), device="cpu")
r = solver_route(sp.scene, **route_settings(s)); r = getattr(r, "relax", r)
r.st.assign(sp.scene.state()); r.ctl.displacement.assign(np.array([[0.0, 0.0, -60.0]]))
sp.scene.apply_constraints(r.st, r.ctl); r._masses(np.full(1, r.mass_safety), np.ones(1, bool)); r._run(np.ones(1, bool))
m = sp.scene.model; K = r._k; st = r.st; one = m.dtype(1.0); ids = r._ids; n = ids.shape[0]
for e in r._dynamic: e.apply(st, r.ctl, r.f, r.tau)
N = 20000
out = []
for nn in (n // 2, n):
    sub = wp.array(ids.numpy()[:nn], dtype=wp.int32, device="cpu")
    c = wp.launch_tiled(K.viscous_step, dim=[nn], block_dim=1, device="cpu", inputs=[r.dofs, r.slots, sub, 0, one, st.x, st.v, r.f, r.f_const, r.f_prev, st.q, st.w, r.tau, r.tau_const, r.tau_prev], record_cmd=True)
    best = 1e9
    for rep in range(3):
        t = time.perf_counter()
        for k in range(N): c.launch()
        best = min(best, 1e6 * (time.perf_counter() - t) / N)
    out.append(best)
print(f"viscous_step: nodes {out[0]:.2f} us, all {out[1]:.2f} us, frames {out[1]-out[0]:.2f} us")

import time, sys, numpy as np, warp as wp; wp.config.quiet=True
from warpgecko import Relaxation
from warpgecko.pulloff import Pulloff, PulloffConfig
from warpgecko.spatula import SpatulaParams, build_spatula
def hist_ok(r): return all(np.isfinite(r.history)) and all(np.isfinite(r.kinetic_energy))
def probe(name, params, steps, tol=1e-6, shift=0.0):
    sp = build_spatula(params, device="cpu"); relax = Relaxation(sp.scene, tol=tol)
    p = Pulloff(sp, relax, progress=False); st = sp.model.state()
    if shift:
        x = st.positions(); x[:, 2] += shift; st.x.assign(x)
    t0=time.perf_counter()
    for z in steps:
        p.ctl.set_displacement((0,0,z)); r = relax.solve(st, p.ctl)
        P, adh, front, gap = p.measure(r.state)
        print(f"{name:12s} z={z:7.1f} conv={r.converged} it={r.iterations} res={r.max_residual:.1e} P={P:8.3f} adh={adh:6.1f} gap={gap:.3f} ok={hist_ok(r)} {time.perf_counter()-t0:.1f}s", flush=True)
        st = r.state
        if not r.converged: break
base = SpatulaParams(n_pad=40, n_shaft=8)
which = sys.argv[1:]
if "deep" in which: probe("deep", base, [-150, -300, -450])
if "core" in which: probe("core", base.with_(initial_gap=0.05), [0.0])
if "below" in which: probe("below", base, [0.0], shift=-11.0)
if "stiff" in which: probe("E*1e3", base.with_(E=2000.0), [-100, -200])
if "soft" in which: probe("E/1e3", base.with_(E=0.002), [-100, -200])
if "a10" in which: probe("alpha10", base.with_(alpha_sp_deg=10.0), [-50, -100])
if "a90" in which: probe("alpha90", base.with_(alpha_sp_deg=90.0), [-50, -100])
if "incr" in which:
    sp = build_spatula(base, device="cpu"); relax = Relaxation(sp.scene, tol=1e-6)
    p = Pulloff(sp, relax, progress=False)
    def go(st, z):
        p.ctl.set_displacement((0,0,z)); r = relax.solve(st, p.ctl); return r
    r0 = go(sp.model.state(), -150.0); print("base", p.measure(r0.state), r0.iterations)
    st = r0.state
    for z in np.arange(-145, -99, 5.0):
        r = go(st, z); st = r.state
    print("small steps", p.measure(st), r.converged)
    r = go(r0.state, -100.0); print("one step", p.measure(r.state), r.converged, r.iterations)
    r = go(r0.state, 300.0); print("jump off", p.measure(r.state), r.converged, r.iterations, hist_ok(r))

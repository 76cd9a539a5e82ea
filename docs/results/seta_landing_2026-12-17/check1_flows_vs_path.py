"""Session check 1: at every pull solve after the first tip switch, where do the implicit route (A),
the explicit route (B, the seta preset until 2026-12-17, 22 h UTC) and Newton sub-stepped from the step's start (C, the quasi-static
path with the tips' branches held) land? The protocol goes on from A."""
import json, sys, time
import numpy as np
from warpgecko.gecko.tip_law import TipLaw
from warpgecko.gecko.multiscale import seta_params
from warpgecko.gecko.seta_pulloff import build_seta_scene
from warpgecko.gecko import presets
from warpgecko.solvers.route import solver_route, route_settings

soft = sys.argv[1] == "soft"
out = sys.argv[2]
u_from = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
nsub = 10
d = json.load(open("docs/results/spatula_paper_300/spatula_pulloff.json"))
law = TipLaw.from_dict(d["tip_law"]); H_sp = float(d["H_sp_nm"])
ss = build_seta_scene(seta_params(H_sp, soft=soft), law, device="cpu")
sc = ss.scene
s = presets.seta_preset(soft)
r = route_settings(s)
A = solver_route(sc, **dict(r, implicit_steps=400))
B = solver_route(sc, **dict(r, implicit_steps=0))  # the explicit landing (the seta preset before 2026-12-17, 22 h UTC)
newton = B.newton
ctl = sc.control()
state = sc.state()
du = s["du"]
def P(st):
    (R, _), = sc.reactions(st, ctl); return float(R[0, 2])
def candidates(st):
    c = st.copy(); sc.update_events(c)
    return ss.tips.attached(c)
log = open(out, "w")
u, switched_any, t0 = 0.0, False, time.perf_counter()
while True:
    u_prev = u
    ctl.set_displacement((0, 0, u))
    first_solve = True
    while True:
        start = state.copy()
        ra = A.solve(start, ctl, **({} if switched_any else {"newton_first": 25}))
        assert ra.converged, ra.message
        rec = None
        if first_solve and switched_any and u >= u_from:
            rb = B.solve(start, ctl)
            # C: Newton along u_prev -> u in nsub sub-steps from the previous equilibrium
            st = start.copy(); ok = True
            for k in range(1, nsub + 1):
                ctl.set_displacement((0, 0, u_prev - du + k * du / nsub))
                rc = newton.solve(st, ctl)
                if not rc.converged:
                    ok = False; break
                st = rc.state
            ctl.set_displacement((0, 0, u))
            xa, xb, xc = (q.x.numpy() for q in (ra.state, rb.state, st))
            ca, cb, cc = candidates(ra.state), candidates(rb.state), candidates(st)
            rec = dict(u=u, P_A=P(ra.state), P_B=P(rb.state), P_C=P(st) if ok else None, newton_ok=ok, sub=k,
                       AC=float(np.abs(xa - xc).max()), BC=float(np.abs(xb - xc).max()), AB=float(np.abs(xa - xb).max()),
                       att_after_A=int(ca.sum()), att_after_B=int(cb.sum()), att_after_C=int(cc.sum()),
                       A_ne_C=int((ca != cc).sum()), B_ne_C=int((cb != cc).sum()), B_ne_A=int((cb != ca).sum()),
                       it_A=int(ra.iterations), it_B=int(rb.iterations), t=time.perf_counter() - t0)
            print(json.dumps(rec), file=log, flush=True)
            if rec["B_ne_A"] or not ok or rec["A_ne_C"]:
                print("DIFF", json.dumps(rec), flush=True)
        state = ra.state
        n = sc.update_events(state)
        first_solve = False
        if n:
            switched_any = True
        else:
            break
    n_att = int(ss.tips.attached(state).sum())
    if n_att == 0:
        break
    u += du
    if int(u) % 500 == 0:
        print(f"u={u:.0f} att={n_att} t={time.perf_counter()-t0:.0f}s", flush=True)
print("done", time.perf_counter() - t0, flush=True)

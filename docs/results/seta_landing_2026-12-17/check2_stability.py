"""Session check 2: at every pull solve after the first switch where Newton sub-stepped (C) lands
apart from the implicit route (A): the lowest eigenvalues of the symmetric part of K_ff at A and at
C (inertia: how many negative), and their energies."""
import json, sys, time
import numpy as np
import scipy.sparse.linalg as spla
from warpgecko.gecko.tip_law import TipLaw
from warpgecko.gecko.multiscale import seta_params
from warpgecko.gecko.seta_pulloff import build_seta_scene
from warpgecko.gecko import presets
from warpgecko.solvers.route import solver_route, route_settings
from warpgecko.solvers.tangent import stiffness

soft = sys.argv[1] == "soft"
out = sys.argv[2]
nsub = int(sys.argv[3]) if len(sys.argv) > 3 else 10
d = json.load(open("docs/results/spatula_paper_300/spatula_pulloff.json"))
law = TipLaw.from_dict(d["tip_law"]); H_sp = float(d["H_sp_nm"])
ss = build_seta_scene(seta_params(H_sp, soft=soft), law, device="cpu")
sc = ss.scene
s = presets.seta_preset(soft)
A = solver_route(sc, **dict(route_settings(s), implicit_steps=400))
newton = A.newton
ctl = sc.control()
state = sc.state()
du = s["du"]
def P(st):
    (R, _), = sc.reactions(st, ctl); return float(R[0, 2])
def low_eigs(st):
    K = stiffness(sc, st, True, ctl).tocsr()
    f = newton.free
    Kf = K[f][:, f]
    S = 0.5 * (Kf + Kf.T)
    Dm = 1.0 / np.sqrt(np.abs(S.diagonal()))
    import scipy.sparse as sp
    Ds = sp.diags(Dm)
    S = (Ds @ S @ Ds).tocsc()
    w = spla.eigsh(S, k=4, sigma=-1e-3, which="LM", return_eigenvectors=False)
    asym = float(abs(Kf - Kf.T).max() / abs(Kf).max())
    return sorted(w.tolist()), asym
def E(st):
    return float(np.sum(sc.energy(st, ctl)))
log = open(out, "w")
u, switched_any, t0 = 0.0, False, time.perf_counter()
while True:
    ctl.set_displacement((0, 0, u))
    first_solve = True
    while True:
        start = state.copy()
        ra = A.solve(start, ctl, **({} if switched_any else {"newton_first": 25}))
        assert ra.converged, ra.message
        if first_solve and switched_any:
            st = start.copy(); ok = True
            for k in range(1, nsub + 1):
                ctl.set_displacement((0, 0, u - du + k * du / nsub))
                rc = newton.solve(st, ctl)
                if not rc.converged:
                    ok = False; break
                st = rc.state
            ctl.set_displacement((0, 0, u))
            AC = float(np.abs(ra.state.x.numpy() - st.x.numpy()).max())
            rec = dict(u=u, newton_ok=ok, sub=k, AC=AC, P_A=P(ra.state))
            if ok and AC > 1e-6:
                rec.update(P_C=P(st), E_A=E(ra.state), E_C=E(st))
                rec["eig_A"], rec["asym_A"] = low_eigs(ra.state)
                rec["eig_C"], rec["asym_C"] = low_eigs(st)
                print(json.dumps(rec), flush=True)
            print(json.dumps(rec), file=log, flush=True)
        state = ra.state
        n = sc.update_events(state)
        first_solve = False
        if n:
            switched_any = True
        else:
            break
    if int(ss.tips.attached(state).sum()) == 0:
        break
    u += du
print("done", time.perf_counter() - t0, flush=True)

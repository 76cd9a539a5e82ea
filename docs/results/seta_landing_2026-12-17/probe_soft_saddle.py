"""Session probe: the soft seta's saddle at its first release (u = 9.5 um). From the saddle,
perturbed along its descent directions (both signs), where do the explicit relaxation + Newton and
the implicit route land, and how many tips are past C there?"""
import json, time
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from warpgecko.gecko.tip_law import TipLaw
from warpgecko.gecko.multiscale import seta_params
from warpgecko.gecko.seta_pulloff import build_seta_scene
from warpgecko.gecko import presets
from warpgecko.solvers.route import solver_route, route_settings
from warpgecko.solvers.stability import negative_eigenvalues
from warpgecko.solvers.tangent import stiffness, free_dofs
from warpgecko.solvers.relaxation import Relaxation
d = json.load(open("docs/results/spatula_paper_300/spatula_pulloff.json"))
ss = build_seta_scene(seta_params(float(d["H_sp_nm"]), soft=True), TipLaw.from_dict(d["tip_law"]), device="cpu")
sc = ss.scene; ctl = sc.control(); st = sc.state()
R = solver_route(sc, **route_settings(presets.seta_preset(True)))
t0 = time.perf_counter()
u = 0.0
while u < 9400.0 + 1:
    ctl.set_displacement((0, 0, u)); st = R.solve(st, ctl, newton_first=25).require().state; u += 100.0
ctl.set_displacement((0, 0, 9500.0))
res = R.solve(st, ctl, newton_first=25)
sad = res.state
print("at 9.5 um:", res.method, res.iterations, "negative eigenvalues", negative_eigenvalues(sc, sad, ctl), f"{time.perf_counter()-t0:.0f}s", flush=True)
def past_C(s):
    c = s.copy(); sc.update_events(c); return ~ss.tips.attached(c)
print("tips past C at the saddle:", np.flatnonzero(past_C(sad)).tolist())
free, _ = free_dofs(sc)
K = stiffness(sc, sad, True, ctl).tocsr()[free][:, free]
S = 0.5 * (K + K.T); dscale = 1 / np.sqrt(np.abs(S.diagonal())); Ds = sp.diags(dscale)
w, V = spla.eigsh((Ds @ S @ Ds).tocsc(), k=4, sigma=-1e-3, which="LM")
print("eigenvalues near 0:", w.tolist())
neg = V[:, w < 0] * dscale[:, None]
relax = Relaxation(sc, tol=1e-6)
E0 = float(sc.energy(sad, ctl)[0])
for j in range(neg.shape[1]):
    v = neg[:, j]
    for sign in (1.0, -1.0):
        p = sad.copy()
        dq = np.zeros(sc.model.n_dofs); dq[free] = sign * v
        x = p.positions(); dx = dq[: 3 * sc.model.n_nodes].reshape(-1, 3)
        scale = 1.0 / np.abs(dx).max()  # the largest node move 1 nm
        R.newton._move(p, x, p.rotations(), (sign * v) * scale, np.ones(1), np.ones(1, bool))
        E1 = float(sc.energy(p, ctl)[0])
        for name, solve in (("explicit", lambda s: relax.solve(s, ctl)), ("route", lambda s: R.solve(s, ctl))):
            r = solve(p)
            print(f"mode {j} sign {sign:+.0f} dE(1 nm) {E1 - E0:+.3e} aJ -> {name}: {r.method} conv {r.converged} it {r.iterations}"
                  f" neg {negative_eigenvalues(sc, r.state, ctl).tolist()} |x - saddle| {np.abs(r.state.positions() - sad.positions()).max():.2f} nm"
                  f" past C {np.flatnonzero(past_C(r.state)).tolist()} t {time.perf_counter()-t0:.0f}s", flush=True)

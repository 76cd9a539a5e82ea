"""Session script, kept with its results: the default route's spatula curve (its scenario run, states captured) and, at 8 of its equilibria, the spectrum of M^-1 K_ff with the scalar Gershgorin masses (safety 1.2).
   python docs/results/block_masses_2026-12-25/spectra_diagonal.py"""
"""Probe: spectrum of M^-1 K (Gershgorin masses, safety 1.2, dt 1) at spatula equilibria."""
import sys, pickle, numpy as np, scipy.sparse.linalg as sla
sys.path.insert(0, "scenarios")
import warp as wp
wp.config.quiet = True
from warpgecko.solvers import hybrid
from warpgecko.solvers.tangent import stiffness, gershgorin_masses, free_dofs
import spatula_pulloff as scenario
caps = []
orig = hybrid.RelaxThenNewton.solve
def logged(self, state, control, *a, **k):
    r = orig(self, state, control, *a, **k)
    if r.converged:
        caps.append((r.state.copy(), control.copy()))
    return r
hybrid.RelaxThenNewton.solve = logged
from warpgecko.gecko import spatula as spmod
scenes = []
ob = spmod.build_spatula
def bs(*a, **k):
    s = ob(*a, **k); scenes.append(s); return s
spmod.build_spatula = bs
import warpgecko.gecko.spatula_pulloff as spp
scenario.main(["--out", "/tmp/spectra_run", "--device", "cpu", "--quiet"])
sc = scenes[-1].scene
m = sc.model
print("captured", len(caps))
free, _ = free_dofs(sc)
for i in np.linspace(0, len(caps) - 1, 8).astype(int):
    st, ctl = caps[i]
    nk = wp.zeros(m.n_nodes, dtype=wp.float64); fk = wp.zeros(m.n_frames, dtype=wp.float64)
    gershgorin_masses(sc, st, nk, fk, safety=1.2, control=ctl)
    mass = np.concatenate([np.repeat(nk.numpy(), 3), np.repeat(fk.numpy(), 3)])[free]
    K = stiffness(sc, st, exact=True, control=ctl).tocsr()[free][:, free]
    Ks = 0.5 * (K + K.T)
    asym = abs(K - K.T).max() / abs(K).max()
    d = 1 / np.sqrt(mass)
    A = (Ks.multiply(d[:, None]).multiply(d[None, :])).tocsc()
    lmax = sla.eigsh(A, k=1, which="LA", return_eigenvectors=False)[0]
    lmin = sla.eigsh(A, k=3, sigma=0, which="LM", return_eigenvectors=False)
    z = float(ctl.displacement.numpy()[0, 2])
    print(f"cap {i} z {z:8.2f}  lmax {lmax:.4f} (bound {4/1.2:.4f})  lmin {np.sort(lmin)}  asym {asym:.1e}  sqrt(kappa) {np.sqrt(lmax/np.sort(lmin)[0]) if np.sort(lmin)[0]>0 else float('nan'):.0f}")

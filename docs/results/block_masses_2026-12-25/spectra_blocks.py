"""Session script, kept with its results: at equilibria of the default route's spatula curve (the
states of spectra_diagonal.py's run), sqrt(1/lambda_min) of M^-1 K_ff with masses scaled to the
bound 1 (lambda_max <= 1):
   python docs/results/block_masses_2026-12-25/spectra_blocks.py            diagonal; blocks with one bound per copy and per block row (floor 1e-9)
   python docs/results/block_masses_2026-12-25/spectra_blocks.py floors     blocks per row, floors 1e-9 to 0.3
   python docs/results/block_masses_2026-12-25/spectra_blocks.py isotropic  floor 0.3 with nodes, frames or all isotropic"""
import sys, numpy as np, scipy.sparse as sp, scipy.sparse.linalg as sla, scipy.linalg as la
mode = sys.argv.pop(1) if len(sys.argv) > 1 else "kinds"
exec(open("docs/results/block_masses_2026-12-25/spectra_diagonal.py").read().split("sc = scenes[-1].scene")[0])
sc = scenes[-1].scene; m = sc.model
free, _ = free_dofs(sc)
freeset = np.zeros(3 * (m.n_nodes + m.n_frames), bool); freeset[free] = True


def spec(Mblocks, Kd):
    ng = Kd.shape[0] // 3
    R = np.zeros_like(Kd)
    for g in range(ng):
        w, V = la.eigh(Mblocks[g]); R[3*g:3*g+3, 3*g:3*g+3] = (V / np.sqrt(w)) @ V.T
    A = sp.csc_matrix((R @ Kd @ R)[np.ix_(free, free)]); A = 0.5 * (A + A.T)
    lmax = sla.eigsh(A, k=1, which="LA", return_eigenvectors=False)[0]
    lmin = np.sort(sla.eigsh(A, k=2, sigma=0, which="LM", return_eigenvectors=False))[0]
    return lmax, lmin


def blocks(Kd, floor):
    """(A_i, rho_i) of every group with the eigenvalue floor ``floor(g)``."""
    ng = Kd.shape[0] // 3
    Ab, Bh = [], []
    for g in range(ng):
        B = Kd[3*g:3*g+3, 3*g:3*g+3]; w, V = la.eigh(B); a = np.abs(w)
        if a.max() == 0: Ab.append(np.eye(3)); Bh.append(np.eye(3)); continue
        a = np.maximum(a, floor(g) * a.max()); Ab.append((V * a) @ V.T); Bh.append((V / np.sqrt(a)) @ V.T)
    rho = np.zeros(ng)
    for g in range(ng):
        for h in range(ng):
            blk = Kd[3*g:3*g+3, 3*h:3*h+3]
            if blk.any(): rho[g] += np.linalg.norm(Bh[g] @ blk @ Bh[h], 2)
    return Ab, rho


N = m.n_nodes
iso = {"nodes": lambda g: 1.0 if g < N else 0.3, "frames": lambda g: 0.3 if g < N else 1.0,
       "none": lambda g: 0.3, "all": lambda g: 1.0}
for i in ([48, 195, 244] if mode == "kinds" else [48, 244]):
    st, ctl = caps[i]
    Kd = stiffness(sc, st, exact=True, control=ctl).toarray(); Kd = 0.5 * (Kd + Kd.T)
    Kd[~freeset] = 0; Kd[:, ~freeset] = 0
    rows = []
    if mode == "kinds":
        nk = wp.zeros(m.n_nodes, dtype=wp.float64); fk = wp.zeros(m.n_frames, dtype=wp.float64)
        gershgorin_masses(sc, st, nk, fk, safety=4.0, control=ctl)
        kk = np.concatenate([nk.numpy(), fk.numpy()])
        Ab, rho = blocks(Kd, lambda g: 1e-9)
        rows = [("diagonal", [kk[g] * np.eye(3) if kk[g] > 0 else np.eye(3) for g in range(len(kk))]),
                ("blocks global bound", [rho.max() * a for a in Ab]),
                ("blocks rho per row", [max(r, 1e-300) * a for r, a in zip(rho, Ab)])]
    for FL in ((1e-9, 1e-3, 1e-2, 1e-1, 0.3) if mode == "floors" else ()):
        Ab, rho = blocks(Kd, lambda g: FL)
        rows.append((f"blocks rho per row, floor {FL:g}", [max(r, 1e-300) * a for r, a in zip(rho, Ab)]))
    for name in (("none", "nodes", "frames", "all") if mode == "isotropic" else ()):
        Ab, rho = blocks(Kd, iso[name])
        rows.append((f"blocks rho per row, floor 0.3, isotropic: {name}", [max(r, 1e-300) * a for r, a in zip(rho, Ab)]))
    for name, M in rows:
        lmax, lmin = spec(M, Kd)
        print(f"cap {i} z {float(ctl.displacement.numpy()[0, 2]):.2f} {name}: lmax {lmax:.3f} (bound 1) "
              f"lmin {lmin:.3e} sqrt(1/lmin) {np.sqrt(1 / lmin):.0f}")

"""Session script, kept with its results: at three equilibria of that curve, sqrt(1/lambda_min) of M^-1 K_ff (masses scaled to the bound 1) for the diagonal masses, blocks with one bound per copy and blocks with one bound per block row.
   python docs/results/block_masses_2026-12-25/spectra_blocks.py"""
import sys, numpy as np, scipy.sparse as sp, scipy.sparse.linalg as sla, scipy.linalg as la
exec(open("docs/results/block_masses_2026-12-25/spectra_diagonal.py").read().split("sc = scenes[-1].scene")[0])
sc = scenes[-1].scene; m = sc.model
free, _ = free_dofs(sc)
freeset = np.zeros(3*(m.n_nodes+m.n_frames), bool); freeset[free] = True
def spec(Mblocks, Kd):
    ng = Kd.shape[0] // 3
    R = np.zeros_like(Kd)
    for g in range(ng):
        w, V = la.eigh(Mblocks[g]); R[3*g:3*g+3, 3*g:3*g+3] = (V / np.sqrt(w)) @ V.T
    A = sp.csc_matrix((R @ Kd @ R)[np.ix_(free, free)]); A = 0.5 * (A + A.T)
    lmax = sla.eigsh(A, k=1, which="LA", return_eigenvectors=False)[0]
    lmin = np.sort(sla.eigsh(A, k=2, sigma=0, which="LM", return_eigenvectors=False))[0]
    return lmax, lmin
for i in [48, 195, 244]:
    st, ctl = caps[i]
    K = stiffness(sc, st, exact=True, control=ctl).tocsr()
    Kd = K.toarray(); Kd = 0.5 * (Kd + Kd.T); Kd[~freeset] = 0; Kd[:, ~freeset] = 0
    ng = Kd.shape[0] // 3
    nk = wp.zeros(m.n_nodes, dtype=wp.float64); fk = wp.zeros(m.n_frames, dtype=wp.float64)
    gershgorin_masses(sc, st, nk, fk, safety=4.0, control=ctl)
    kk = np.concatenate([nk.numpy(), fk.numpy()])
    Md = [kk[g] * np.eye(3) if kk[g] > 0 else np.eye(3) for g in range(ng)]
    Ab, Bh = [], []
    for g in range(ng):
        B = Kd[3*g:3*g+3, 3*g:3*g+3]; w, V = la.eigh(B); a = np.abs(w)
        if a.max() == 0: Ab.append(np.eye(3)); Bh.append(np.eye(3)); continue
        a = np.maximum(a, 1e-9 * a.max()); Ab.append((V * a) @ V.T); Bh.append((V / np.sqrt(a)) @ V.T)
    rho = np.zeros(ng)
    for g in range(ng):
        for h in range(ng):
            blk = Kd[3*g:3*g+3, 3*h:3*h+3]
            if blk.any(): rho[g] += np.linalg.norm(Bh[g] @ blk @ Bh[h], 2)
    Ml = [max(rho[g], 1e-300) * Ab[g] for g in range(ng)]
    Mg = [rho.max() * Ab[g] for g in range(ng)]
    for name, M in (("diagonal", Md), ("blocks global beta", Mg), ("blocks local rho", Ml)):
        lmax, lmin = spec(M, Kd)
        print(f"cap {i} {name}: lmax {lmax:.3f} (bound 1) lmin {lmin:.3e} sqrt(1/lmin) {np.sqrt(1/lmin):.0f}")
    print("  rho range", rho[rho>0].min(), np.median(rho[rho>0]), rho.max(), "argmax", rho.argmax(), "n_nodes", m.n_nodes)

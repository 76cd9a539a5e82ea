"""Session script, kept with its results: the time of a block-mass refresh of the paper's spatula at
rest (50 refreshes) and its rho_i against numpy's SVD of the same blocks; rho saved to OUT.npy:
    python docs/results/block_masses_refresh_2026-12-25/rho.py OUT.npy"""
import sys, time, numpy as np, warp as wp
wp.config.quiet = True
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import build_spatula, SpatulaParams
from warpgecko.solvers.masses import FictitiousMasses
s = spatula_settings("default", solver="relax")
sp = build_spatula(SpatulaParams().with_(n_pad=s["n_pad"], n_shaft=s["n_shaft"]), device="cpu")
st = sp.scene.state(); ctl = sp.scene.control()
fm = FictitiousMasses(sp.scene, "blocks")
fm.refresh(st, ctl, np.full(1, 1.2), np.ones(1, bool))
t = time.perf_counter()
for _ in range(50): fm.refresh(st, ctl, np.full(1, 1.2), np.ones(1, bool))
print(f"blocks refresh {1e3 * (time.perf_counter() - t) / 50:.2f} ms")
np.save(sys.argv[1], fm._rho.numpy())
blocks = fm._pattern.assemble(st, exact=True, control=ctl).numpy().reshape(-1, 3, 3)
root = fm._root.numpy(); ip = fm._indptr.numpy(); ind = fm._indices.numpy(); free = fm._free.numpy()
ref = np.zeros(len(root))
for i in range(len(root)):
    if not free[i]: continue
    ref[i] = sum(np.linalg.norm(root[i] @ blocks[k] @ root[ind[k]], 2) for k in range(ip[i], ip[i + 1]) if free[ind[k]])
np.save(sys.argv[1].replace(".npy", "_ref.npy"), ref)
rho = fm._rho.numpy(); m = ref > 0
print("vs numpy: max rel", np.abs(rho[m] / ref[m] - 1).max(), "below", (rho[m] < ref[m] * (1 - 1e-14)).sum())

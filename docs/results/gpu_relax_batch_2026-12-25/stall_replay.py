"""Session script: replay a captured stalled solve (stall_capture.py's npz) on DEVICE: the copy's
variant alone, its start state and control, relaxation alone with the route's settings; prints the
per-chunk worst ratio to the tolerances and how far the nodes moved from the start, and the result.
With --no-give-up the solve runs to max_iter without the give-up rule (to see where it goes).

    python3 stall_replay.py NPZ VARIANT DEVICE [--no-give-up] [--max-iter N]
"""
import json, os, sys
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../scenarios"))
from bench_spatula_batch import variants
from warpgecko.gecko.presets import spatula_settings
from warpgecko.gecko.spatula import build_spatula
from warpgecko.solvers import relaxation as R
from warpgecko.solvers.route import route_settings, solver_route

npz, variant, device = sys.argv[1], int(sys.argv[2]), sys.argv[3]
d = np.load(npz)
settings = spatula_settings("fast", solver="relax")
p = variants(variant + 1, 0.05, 1)[variant].with_(n_pad=settings["n_pad"], n_shaft=settings["n_shaft"])
sp = build_spatula([p], device=device)
solver = solver_route(sp.scene, **route_settings(settings))
if "--no-give-up" in sys.argv:
    solver._gives_up = lambda marks, max_iter: ""
max_iter = int(sys.argv[sys.argv.index("--max-iter") + 1]) if "--max-iter" in sys.argv else None
st, ctl = sp.scene.state(), sp.scene.control()
st.x.assign(d["x"].astype(np.float64))
st.q.assign(d["q"].astype(np.float64))
ctl.set_displacement(d["u"][None, :])
for name, v in json.loads(str(d["acts"])).items():
    ctl.set_activation(name, v)
x0 = d["x"].astype(np.float64)
orig = R.Relaxation._measures


def measures(self):
    res, disp = orig(self)
    moved = np.abs(self.st.x.numpy() - x0).max()
    print(f"  p {float(self._progress(res, disp)[0]):10.4g}  force {float(res[0]):.3e}  disp {float(disp[0]):.3e}  "
          f"max node move {moved:.4f} nm", flush=True)
    return res, disp


R.Relaxation._measures = measures
res = solver.solve(st, ctl, max_iter=max_iter)
print("converged", res.converged, res.iterations, res.message[:300])
x = res.state.x.numpy()
print("z of the pad's lowest node", x[:, 2].min(), "start", x0[:, 2].min(), "max move", np.abs(x - x0).max())


"""Session script: run the bench's first B variants by relaxation alone (fast preset) on DEVICE and,
for every copy whose relaxation gives up as stagnated, save the solve's start (that copy's x and q,
its clamp displacement and activations, the solve's max_iter) and the copy's per-chunk marks
(iterations, worst ratio to the tolerances) to OUT/stall_<n>.npz, as it happens; at the end
OUT/stall_summary.json lists the failed variants and their whole reasons.

    python3 stall_capture.py OUT DEVICE B
"""
import json, os, sys, time
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "../../../scenarios"))
from bench_spatula_batch import variants
from warpgecko.solvers import relaxation as R
from warpgecko.gecko.spatula_batch import run_batch

out, device, B = sys.argv[1], sys.argv[2], int(sys.argv[3])
os.makedirs(out, exist_ok=True)
found = {"n": 0, "marks": {}}
orig_gives_up, orig_solve = R.Relaxation._gives_up, R.Relaxation.solve


def gives_up(self, marks, max_iter):
    why = orig_gives_up(self, marks, max_iter)
    if why:
        found["marks"][id(marks)] = (list(marks), why)
    return why


def solve(self, state, control, *a, **k):
    m = self.scene.model
    x0, q0 = state.x.numpy().copy(), state.q.numpy().copy()
    u0 = control.displacement.numpy().copy()
    acts = {n: v.numpy().copy() for n, v in control.activations.items()}
    found["marks"].clear()
    res = orig_solve(self, state, control, *a, **k)
    stalled = [c for c, r in enumerate(res.copy_reason) if "stagnated" in r]
    if stalled:
        by_reason = {why: mk for mk, why in found["marks"].values()}
        for c in stalled:
            nodes, frames = m.host["node_copy"] == c, m.host["frame_copy"] == c
            mk = by_reason.get(res.copy_reason[c], [])
            path = os.path.join(out, f"stall_{found['n']}.npz")
            np.savez(path, copy=c, x=x0[nodes], q=q0[frames], u=u0[c],
                     acts=json.dumps({n: float(v[c]) for n, v in acts.items()}),
                     max_iter=json.dumps(k.get("max_iter") if np.ndim(k.get("max_iter")) == 0 else
                                         int(np.asarray(k.get("max_iter"))[c])),
                     marks=np.array(mk, dtype=float), reason=res.copy_reason[c],
                     iterations=int(res.copy_iterations[c]), tolerances=repr(self.tolerances))
            found["n"] += 1
            print(f"stall {found['n']}: copy {c}, {res.copy_reason[c][:160]}", flush=True)
    return res


R.Relaxation._gives_up, R.Relaxation.solve = gives_up, solve
t0 = time.perf_counter()
got = run_batch(variants(B, 0.05, 1), "fast", device=device, progress=False, solver="relax")
summary = {"B": B, "device": device, "wall_s": time.perf_counter() - t0,
           "failed": [{"variant": i, "reason": r["reason"]} for i, r in enumerate(got) if r["status"] != "ok"],
           "P_max_nN": [r.get("P_max_nN") for r in got]}
json.dump(summary, open(os.path.join(out, "stall_summary.json"), "w"), indent=1)
print(json.dumps(summary["failed"], indent=1), summary["wall_s"], flush=True)

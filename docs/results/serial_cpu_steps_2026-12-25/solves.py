"""Session script, kept with its results: one JSON line per solve of a spatula_pulloff.py run (clamp
displacement, branch, required, a bisection midpoint (stop), guesses, iterations, converged, wall s).
    python docs/results/serial_cpu_steps_2026-12-25/solves.py LOG.jsonl -- <spatula_pulloff.py flags>"""
import sys, json, runpy, time
log = open(sys.argv[1], "w")
import warpgecko.gecko.spatula_pulloff as sp
orig = sp.solve_requests
def logged(spatula, solver, req, work, ctl, cfg, batch=None, spent=None):
    before = None if spent is None else spent.copy()
    t = time.perf_counter()
    out = orig(spatula, solver, req, work, ctl, cfg, batch, spent)
    r = req[0]
    its = int((spent - before)[0]) if spent is not None else -1
    log.write(json.dumps(dict(z=r.z, branch=r.branch, required=r.required, stop=r.stop is not None,
                              guesses=len(r.guesses), its=its, ok=out[0] is not None and not isinstance(out[0], Exception),
                              s=time.perf_counter() - t)) + "\n"); log.flush()
    return out
sp.solve_requests = logged
sys.argv = ["spatula_pulloff.py"] + sys.argv[3:]
import os
runpy.run_path(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "scenarios", "spatula_pulloff.py"), run_name="__main__")

"""Session script, kept with its results: iterations per phase of the solves logged by solves.py
(steps, and a jump's bisection midpoints that converged or not).
    python docs/results/serial_cpu_steps_2026-12-25/breakdown.py LOG.jsonl [LOG2.jsonl ...]"""
import collections, json, sys

for f in sys.argv[1:]:
    rows = [json.loads(line) for line in open(f)]
    agg = collections.OrderedDict()
    for r in rows:
        kind = ("midpoint, " + ("converged" if r["ok"] else "past the fold")) if r["stop"] else "step"
        a = agg.setdefault((r["branch"], kind), [0, 0])
        a[0] += 1
        a[1] += r["its"]
    total = sum(a[1] for a in agg.values())
    print(f"{f}: {len(rows)} solves, {total} iterations")
    for (branch, kind), (n, its) in agg.items():
        print(f"  {branch:10s} {kind:26s} {n:4d} solves {its:9d} iterations ({100 * its / total:4.1f} %)")

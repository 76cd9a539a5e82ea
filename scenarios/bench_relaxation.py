#!/usr/bin/env python
"""Benchmark of the relaxation engine (issue: rod engine, performance).

For straight cantilevers of 336 and 2000 nodes (L = 1000 nm, d = 100 nm, E = 2 GPa) under a large
dead tip load (P L^2/EI = 5), batch 1 and batch B (default 1024 on a GPU, 16 on the CPU):

* throughput: node-iterations per second and microseconds per iteration of the captured loop;
* time to equilibrium: wall time and iterations of a solve from the straight state to the
  residual tolerance (1e-8 of the tip load), per relaxation variant (kinetic, viscous, FIRE);
* on the CPU: our Newton solver on the same problem, from the straight rod to the full load in one
  step (as the relaxation; ``protocol.follow`` halves it should it fail) and in five load steps
  (the earlier rows of docs/benchmarks.md), and PyElastica's CosseratRod stepping the
  same rod (ns per element-step, and damped time to Newton's tip within 1e-4 of L), if pyelastica
  is installed (extra 'bench');
* with --compare-cpu on a GPU: the CPU and GPU equilibria (cantilever and a branched tree).

Writes DIR/bench_relaxation.json and .csv after every measurement (``complete`` false until the
end, so that a run cut short keeps what it measured) and a PNG at the end; prints a table.

    python scenarios/bench_relaxation.py --out out/bench --device cpu
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from warpgecko.io import cli

L, D, E = 1000.0, 100.0, 2.0
EI = E * np.pi * D**4 / 64.0
P_TIP = 5.0 * EI / L**2  # nN


def parser():
    ap = cli.parser(__doc__)
    cli.add_common(ap, record=False, progress=False)
    ap.add_argument("--nodes", type=cli.positive_list(int, "--nodes"), default=[336, 2000],
                    help="node counts of the cantilevers, comma-separated")
    ap.add_argument("--batch", type=cli.positive(int, "--batch"),
                    help="the large batch, copies (default: 1024 on a GPU, 16 on the CPU)")
    ap.add_argument("--methods", type=cli.subset("--methods", ("kinetic", "viscous", "fire")),
                    default=["kinetic", "viscous", "fire"], help="relaxation variants, comma-separated")
    ap.add_argument("--tol", type=cli.positive(float, "--tol"), default=1e-8,
                    help="relaxation tolerance on the residual, relative to the tip load")
    ap.add_argument("--max-solve-s", type=cli.positive(float, "--max-solve-s"), default=300.0,
                    help="skip a time-to-equilibrium run whose estimate (from the batch-1 iterations) exceeds this, s")
    ap.add_argument("--compare-cpu", action="store_true",
                    help="also solve on the CPU and compare the equilibria (GPU runs; off by default)")
    ap.add_argument("--no-pyelastica", action="store_true",
                    help="leave out the PyElastica reference (default: measured on the CPU when installed)")
    return ap


def cantilever_scene(n_nodes, B, device):
    from warpgecko.cantilever import cantilever

    return cantilever(n_nodes - 1, length=L, tip_force=(0.0, 0.0, -P_TIP), copies=B, device=device)


def throughput(c, method, iterations):
    """Microseconds per iteration of the captured relaxation loop (warm, no host synchronisation)."""
    import warp as wp

    from warpgecko import Relaxation

    m = c.model
    R = Relaxation(c.scene, method=method, tol=1e-8, max_iter=8, chunk=iterations)
    R.solve(c.scene.state(), c.scene.control())  # compiles, captures the graph
    R.st.assign(c.scene.state())
    R._reset_dynamics(np.ones(m.n_copies, dtype=bool))
    R.slots.unconverged.fill_(1)
    R.it.zero_()
    R.cond.fill_(1)
    wp.synchronize_device(m.device)
    t0 = time.perf_counter()
    wp.capture_launch(R._graph)
    wp.synchronize_device(m.device)
    el = time.perf_counter() - t0
    n = int(R.it.numpy()[0])
    return el / n * 1e6, n


def kernel_time(c, method, bodies=50):
    """GPU time of the kernels alone per iteration (Warp's CUDA activity timers over ``bodies`` eager
    launches of the loop body), in microseconds, and the five costliest kernels (us per iteration)."""
    import warp as wp

    from warpgecko import Relaxation

    m = c.model
    R = Relaxation(c.scene, method=method, tol=1e-8, max_iter=8, chunk=8)
    R.solve(c.scene.state(), c.scene.control())
    R.st.assign(c.scene.state())
    R._reset_dynamics(np.ones(m.n_copies, dtype=bool))
    wp.timing_begin(cuda_filter=wp.TIMING_KERNEL)
    for _ in range(bodies):
        R._body()
    results = wp.timing_end()
    per = {}
    for r in results:
        per[r.name] = per.get(r.name, 0.0) + r.elapsed * 1e3 / (4 * bodies)
    top = dict(sorted(per.items(), key=lambda kv: -kv[1])[:5])
    return sum(per.values()), top


def solve_time(c, method, tol, max_iter):
    from warpgecko import Relaxation

    R = Relaxation(c.scene, method=method, tol=tol, max_iter=max(max_iter, 8))
    R.solve(c.scene.state(), c.scene.control(), max_iter=8)  # compile and capture outside the timing
    t0 = time.perf_counter()
    r = R.solve(c.scene.state(), c.scene.control())
    return time.perf_counter() - t0, r


def newton_reference(n_nodes, load_factors):
    """Our Newton solver from the straight rod through ``load_factors`` (``protocol.follow``, which
    halves a step that fails): (wall s, Newton iterations, equilibrium positions)."""
    from warpgecko import Newton
    from warpgecko.protocol import follow

    c = cantilever_scene(n_nodes, 1, "cpu")
    t0 = time.perf_counter()
    steps = follow(Newton(c.scene), c.scene.state(), c.scene.control(), load_factors)
    wall = time.perf_counter() - t0
    return wall, sum(s.result.iterations for s in steps), steps[-1].state.positions()


def main(argv=None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    cli.check_out(ap, args.out)
    cli.start_warp(args.verbose)
    from warpgecko.device import resolve_device
    from warpgecko.io.outputs import environment, staged_output, write_csv, write_json

    try:
        device = resolve_device(args.device)
    except ValueError as err:
        ap.error(f"--device: {err}")
    gpu = device.startswith("cuda")
    big = args.batch or (1024 if gpu else 16)
    nodes = args.nodes
    methods = args.methods
    rows, notes = [], []
    ref = {}
    compare = {}

    def write(complete: bool) -> None:
        """The rows so far into --out (a run cut short keeps what it measured); the plot at the end."""
        with staged_output(args.out, "scenarios/bench_relaxation.py") as tmp:
            write_json(tmp / "bench_relaxation.json", {"rows": rows, "notes": notes, "cpu_vs_gpu": compare,
                                                        "complete": complete, "tip_force_nN": P_TIP, "tol": args.tol,
                                                        "environment": environment(device)})
            write_csv(tmp / "bench_relaxation.csv", rows)
            if complete:
                plot(rows, tmp / "bench_relaxation.png", device)
    if gpu and args.compare_cpu:  # first: the check that matters most on a machine held for minutes
        compare = compare_cpu_gpu(device)
        print("cpu vs gpu:", compare, flush=True)
    newton_reference(16, [1.0])  # loads Newton's kernels outside the timing, as the relaxation's below
    for n in nodes:
        # the time to equilibrium from the straight rod, as the relaxation's below (the full load at
        # once), and the five load steps of the earlier rows of docs/benchmarks.md
        for what, factors in (("newton", [1.0]), ("newton-5-steps", np.linspace(0.2, 1.0, 5))):
            wall, its, x = newton_reference(n, factors)
            if what == "newton":
                ref[n] = x
            rows.append({"what": what, "device": "cpu", "nodes": n, "batch": 1, "method": "newton",
                         "wall_s": wall, "iterations": its, "us_per_iter": None, "node_it_per_s": None,
                         "converged": True, "tip_error_rel": float(np.abs(x - ref[n]).max() / L)})
            print(f"{what:15s} cpu  n={n:5d}: {wall:8.3f} s, {its} Newton iterations "
                  f"({len(factors)} load step{'s' if len(factors) > 1 else ''}), |x - x_newton|/L = "
                  f"{rows[-1]['tip_error_rel']:.1e}", flush=True)
    write(complete=False)
    b1_its = {}
    for n in nodes:
        for B in (1, big):
            c = cantilever_scene(n, B, device)
            for meth in methods:
                k = 20000 if B == 1 else max(200, int(2e7 / (n * B)))
                us, done = throughput(c, meth, k)
                row = {"what": "throughput", "device": device, "nodes": n, "batch": B, "method": meth,
                       "us_per_iter": us, "node_it_per_s": n * B / (us * 1e-6), "iterations": done, "wall_s": None,
                       "converged": None, "tip_error_rel": None}
                if gpu:  # where the time goes: kernels against the graph's launch overhead
                    row["kernel_us_per_iter"], row["top_kernels_us_per_iter"] = kernel_time(c, meth)
                rows.append(row)
                print(f"through  {device:6s} n={n:5d} B={B:5d} {meth:8s}: {us:9.2f} us/iter, "
                      f"{row['node_it_per_s']:.3g} node-it/s"
                      + (f", kernels alone {row['kernel_us_per_iter']:.2f} us/iter {row['top_kernels_us_per_iter']}"
                         if gpu else ""), flush=True)
                cap = int(args.max_solve_s / (us * 1e-6))
                if B > 1 and b1_its.get((n, meth), cap + 1) > cap:
                    need = b1_its.get((n, meth), cap + 1)
                    need = f"needed {need}" if need <= cap else "did not converge within the cap of"
                    notes.append(f"time to equilibrium not run for {device} n={n} B={B} {meth}: batch 1 {need} "
                                 f"iterations, x {us:.0f} us/iter > --max-solve-s {args.max_solve_s:g}")
                    continue
                wall, r = solve_time(c, meth, args.tol, cap)
                if B == 1:
                    b1_its[(n, meth)] = r.iterations if r.converged else cap + 1
                x = r.state.positions()[:n]
                err = float(np.abs(x - ref[n]).max() / L)
                rows.append({"what": "solve", "device": device, "nodes": n, "batch": B, "method": meth,
                             "wall_s": wall, "iterations": r.iterations, "us_per_iter": wall / max(r.iterations, 1) * 1e6,
                             "node_it_per_s": n * B * r.iterations / wall, "converged": r.converged,
                             "tip_error_rel": err})
                print(f"solve    {device:6s} n={n:5d} B={B:5d} {meth:8s}: {wall:9.3f} s, {r.iterations} it, "
                      f"converged={r.converged}, |x - x_newton|/L = {err:.1e}", flush=True)
                write(complete=False)
    if not gpu and not args.no_pyelastica:
        try:
            import pyelastica_reference as pe
        except ImportError as exc:
            notes.append(f"PyElastica not measured: {exc}")
        else:
            for n in nodes:
                try:
                    thr = pe.step_throughput(n - 1, length=L, d=D, E=E, tip_force=(0.0, 0.0, -P_TIP))
                    rows.append({"what": "pyelastica-step", "device": "cpu", "nodes": n, "batch": 1,
                                 "method": "PositionVerlet", "us_per_iter": thr["us_per_step"],
                                 "node_it_per_s": n / (thr["us_per_step"] * 1e-6), "iterations": None, "wall_s": None,
                                 "converged": None, "tip_error_rel": None,
                                 "ns_per_element_step": thr["ns_per_element_step"]})
                    print(f"pyelastica cpu n={n:5d}: {thr['ns_per_element_step']:.1f} ns per element-step", flush=True)
                    # the two rod models differ by ~1e-3 L at this load (pyelastica_reference.py):
                    # the target is PyElastica's own equilibrium, as for our relaxation ours
                    own = pe.static_tip(n - 1, tol=1e-7, length=L, d=D, E=E, tip_force=(0.0, 0.0, -P_TIP),
                                        max_wall_s=args.max_solve_s)
                    notes.append(f"PyElastica n={n}: its equilibrium tip differs from our Newton tip by "
                                 f"{np.linalg.norm(np.asarray(own['tip']) - ref[n][-1]) / L:.2e} L")
                    tt = pe.time_to_tip(n - 1, own["tip"], tol=1e-4, length=L, d=D, E=E,
                                        tip_force=(0.0, 0.0, -P_TIP), max_wall_s=args.max_solve_s)
                    rows.append({"what": "pyelastica-damped", "device": "cpu", "nodes": n, "batch": 1,
                                 "method": "AnalyticalLinearDamper", "wall_s": tt["wall_s"], "iterations": tt["steps"],
                                 "us_per_iter": tt["wall_s"] / max(tt["steps"], 1) * 1e6, "node_it_per_s": None,
                                 "converged": tt["converged"], "tip_error_rel": tt["tip_error_rel"]})
                    print(f"pyelastica cpu n={n:5d}: damped to the tip: {tt['wall_s']:.1f} s, converged={tt['converged']}, "
                          f"tip error {tt['tip_error_rel']:.1e}", flush=True)
                except Exception as exc:  # report, do not hide
                    notes.append(f"PyElastica n={n} failed: {type(exc).__name__}: {exc}")
    write(complete=True)
    for n in notes:
        print("note:", n)
    return 0


def compare_cpu_gpu(device) -> dict:
    """Max position difference (relative to the size) between CPU and GPU equilibria, float64."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from helpers import branched_network

    from warpgecko import Clamp, Elasticity, Model, PointLoad, Relaxation, Scene

    out = {}
    for name in ("cantilever", "tree"):
        xs = []
        for dev in ("cpu", device):
            if name == "cantilever":
                c = cantilever_scene(336, 1, dev)
                sc = c.scene
            else:
                net, top, bf, leaves, _ = branched_network()
                m = Model(net, device=dev)
                sc = Scene(m, [Elasticity(m), PointLoad(m, leaves, (5.0, 0.0, 2.0))], [Clamp(m, [top], [bf])],
                           force_scale=5.4, length_scale=400.0)
            # tight, but reachable: at 3 x its round-off floor the 336-node cantilever stopped
            # unconverged (stagnated) on both the H100 and its host's CPU; compared states must be
            # equilibria, so that the comparison measures the devices, not where each stopped
            tol = max(1e-11, 10.0 * sc.roundoff_floor())
            r = Relaxation(sc, method="viscous", tol=tol).solve(sc.state(), sc.control())
            xs.append((r.converged, r.state.positions(), r.iterations))
        size = np.ptp(xs[0][1], axis=0).max()
        out[name] = {"max_diff_rel": float(np.abs(xs[0][1] - xs[1][1]).max() / size),
                     "converged": [xs[0][0], xs[1][0]], "iterations": [xs[0][2], xs[1][2]], "tol": tol}
    return out


def plot(rows, path, device):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    thr = [r for r in rows if r["what"] == "throughput"]
    labels = [f"n={r['nodes']}\nB={r['batch']}\n{r['method']}" for r in thr]
    a.bar(range(len(thr)), [r["node_it_per_s"] for r in thr], color="tab:blue")
    a.set_xticks(range(len(thr)), labels, fontsize=6)
    a.set_yscale("log")
    a.set_ylabel("node-iterations per second")
    a.set_title(f"relaxation throughput ({device})")
    sol = [r for r in rows if r["what"] in ("solve", "newton", "pyelastica-damped")]
    b.bar(range(len(sol)), [r["wall_s"] for r in sol],
          color=["tab:green" if r["what"] == "newton" else "tab:orange" if "pyelastica" in r["what"] else "tab:blue"
                 for r in sol])
    b.set_xticks(range(len(sol)), [f"{r['what']}\nn={r['nodes']} B={r['batch']}\n{r['method']}" for r in sol],
                 fontsize=6)
    b.set_yscale("log")
    b.set_ylabel("wall time to equilibrium (s)")
    b.set_title("time to equilibrium (blue: relaxation, green: Newton, orange: PyElastica)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(cli.run(main))

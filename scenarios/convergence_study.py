#!/usr/bin/env python
"""Convergence study of the solvers' stopping rule (issue 13) on the hard cantilevers of
``warpgecko.verification``: for every case, route (Newton in 10 load steps, the Newton route, relaxation
alone, all with their defaults) and mesh, whether it converged or why not, the tip error against the
fine-mesh Newton reference, the first-order error estimate |K^-1 g| of the returned state, the
iterations and the wall time. Writes DIR/convergence.json after every run (``complete`` false until
the last: a study cut short keeps what it measured) and prints a table.

    python scenarios/convergence_study.py --out docs/results/convergence_cpu --device cpu
"""
from __future__ import annotations

import sys
import time

import numpy as np

from warpgecko.io import cli

ROUTES = ("newton", "route", "relax")


def parser():
    from warpgecko.verification import CASES

    ap = cli.parser(__doc__)
    cli.add_common(ap, record=False, progress=False)
    ap.add_argument("--cases", type=cli.subset("--cases", tuple(CASES)), default=list(CASES),
                    help="comma-separated hard cases of warpgecko.verification")
    return ap


def main(argv=None) -> int:
    from warpgecko.verification import CASES

    ap = parser()
    args = ap.parse_args(argv)
    cli.check_out(ap, args.out)
    cli.start_warp(args.verbose)
    from warpgecko import Newton
    from warpgecko.device import resolve_device
    from warpgecko.io.outputs import environment, staged_output, write_json
    from warpgecko.verification import L, default_routes

    try:
        device = resolve_device(args.device)
    except ValueError as err:
        ap.error(f"--device: {err}")
    rows = []

    def write(complete: bool) -> None:
        """The rows so far into --out (a study cut short keeps what it measured)."""
        with staged_output(args.out, "scenarios/convergence_study.py") as tmp:
            write_json(tmp / "convergence.json", {"reference_mesh": {k: v[2] for k, v in CASES.items()}, "rows": rows,
                                                   "complete": complete, "environment": environment(device)})

    for name in args.cases:
        build, meshes, n_ref = CASES[name]
        scene, tip = build(n_ref)
        ref = Newton(scene).solve(scene.state(), scene.control()).require().state.positions()[tip]
        for route in ROUTES:
            for n in meshes:
                scene, tip = build(n)
                t0 = time.perf_counter()
                res = default_routes(scene)[route]()
                wall = time.perf_counter() - t0
                est = Newton(scene).error_estimate(res.state, scene.control()).max()
                row = {"case": name, "route": route, "n_elements": n, "converged": bool(res.converged),
                       "method": res.method, "message": res.message,
                       "tip_error_over_L": float(np.linalg.norm(res.state.positions()[tip] - ref) / L),
                       "error_estimate_over_L": float(est), "iterations": int(res.iterations),
                       "chunks_or_newton_iterations": len(res.history), "wall_s": wall,
                       "tolerances": {"force": res.tolerances.force,
                                      "displacement": res.tolerances.displacement}}
                rows.append(row)
                print(f"{name:17s} {route:6s} n={n:4d} converged={row['converged']!s:5s} "
                      f"tip error {row['tip_error_over_L']:.3e} L  estimate {est:.1e} L  "
                      f"{row['iterations']:8d} it  {wall:6.1f} s  {res.message[:60]}", flush=True)
                write(complete=False)
    for name in args.cases:
        for route in ROUTES:
            e = [r["tip_error_over_L"] for r in rows if r["case"] == name and r["route"] == route and r["converged"]]
            if len(e) > 1:
                print(f"{name:17s} {route:6s} orders {np.round(np.log2(np.array(e[:-1]) / np.array(e[1:])), 3)}")
    write(complete=True)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))

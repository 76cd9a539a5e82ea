#!/usr/bin/env python
"""Per-variant wall time of the batched spatula pull-off against the batch size B (issue 11).

For each B in --sizes, ``spatula_batch.run_batch`` runs B variants of the paper's spatula (A_H and
E drawn lognormally with a 5 % coefficient of variation, --seed) on the --accuracy preset with the
given overrides; the wall time of the batch divided by B is the per-variant time (goal on the CPU:
at B = 64 at most half of the B = 1 time). Also reported: how many copies failed, and the batch's
P_max range. Writes DIR/bench_spatula_batch.json after every size (``complete`` false until the
last: an interrupted run keeps the sizes it finished) and prints a table.

    python scenarios/bench_spatula_batch.py --out out/bench_batch --sizes 1,4,16,64
"""
from __future__ import annotations

import sys
import time

import numpy as np

from warpgecko.io.cli import add_common, parser as make_parser, positive, positive_list, run, start_warp


def parser():
    ap = make_parser(__doc__)
    add_common(ap, record=False, progress=True)
    ap.add_argument("--sizes", type=positive_list(int, "--sizes"), default=[1, 4, 16, 64],
                    help="batch sizes B to time (comma-separated)")
    ap.add_argument("--accuracy", choices=["fast", "default", "reference"], default="fast",
                    help="the spatula preset (mesh, step, route)")
    ap.add_argument("--n-pad", type=positive(int, "--n-pad"), help="pad elements (default: the preset's)")
    ap.add_argument("--n-shaft", type=positive(int, "--n-shaft"), help="shaft elements (default: the preset's)")
    ap.add_argument("--du", type=positive(float, "--du"), help="load step, nm (default: the preset's)")
    ap.add_argument("--cv", type=positive(float, "--cv", zero_ok=True), default=0.05,
                    help="coefficient of variation of A_H and E among the variants")
    ap.add_argument("--seed", type=int, default=1, help="seed of the variants")
    return ap


def variants(n: int, cv: float, seed: int):
    from warpgecko.gecko.spatula import SpatulaParams

    rng = np.random.default_rng(seed)
    s = np.sqrt(np.log1p(cv * cv))
    base = SpatulaParams()
    draw = lambda mean: mean * np.exp(rng.normal(-0.5 * s * s, s, n))  # noqa: E731 lognormal, mean kept
    return [base.with_(A_H=float(a), E=float(e)) for a, e in zip(draw(base.A_H), draw(base.E))]


def main(argv=None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    from warpgecko.io.cli import check_out

    check_out(ap, args.out)
    start_warp(args.verbose)
    from warpgecko.device import resolve_device
    from warpgecko.gecko.spatula_batch import run_batch
    from warpgecko.io.outputs import environment, staged_output, write_json

    device = resolve_device(args.device)
    over = {k: v for k, v in (("n_pad", args.n_pad), ("n_shaft", args.n_shaft), ("du", args.du)) if v is not None}
    run_batch(variants(1, args.cv, args.seed), args.accuracy, device=device, progress=False,
              **dict(over, n_pad=over.get("n_pad", 20), n_shaft=over.get("n_shaft", 4), du=50.0))  # compile
    rows = []

    def write(complete: bool) -> None:
        """The rows so far (each finished size is kept should a later one be interrupted or fail)."""
        with staged_output(args.out, "scenarios/bench_spatula_batch.py") as tmp:
            write_json(tmp / "bench_spatula_batch.json",
                       {"rows": rows, "complete": complete, "sizes_asked": args.sizes, "accuracy": args.accuracy,
                        "overrides": over, "cv": args.cv, "seed": args.seed, "environment": environment(str(device))})

    for i, B in enumerate(args.sizes):
        ps = variants(B, args.cv, args.seed)
        t0 = time.perf_counter()
        out = run_batch(ps, args.accuracy, device=device, progress=not args.quiet, **over)
        wall = time.perf_counter() - t0
        ok = [r for r in out if r["status"] == "ok"]
        P = [r["P_max_nN"] for r in ok]
        first = rows[0]["per_variant_s"] if rows else wall / B
        rows.append({"B": B, "wall_s": wall, "per_variant_s": wall / B, "per_variant_over_first": wall / B / first,
                     "failed": B - len(ok),
                     "reasons": sorted({r["reason"][:200] for r in out if r["status"] != "ok"}),
                     "P_max_nN_min": min(P, default=None), "P_max_nN_max": max(P, default=None)})
        print(f"B={B:4d}: {wall:8.1f} s, {wall / B:7.2f} s per variant, {B - len(ok)} failed"
              + (f", P_max {min(P):.4f} .. {max(P):.4f} nN" if P else ""), flush=True)
        write(complete=i == len(args.sizes) - 1)
    return 0


if __name__ == "__main__":
    sys.exit(run(main))

#!/usr/bin/env python
"""Per-variant wall time of the batched spatula pull-off against the batch size B (issue 11).

For each B in --sizes, ``spatula_batch.run_batch`` runs the first B variants of the paper's spatula
(A_H and E drawn lognormally with a 5 % coefficient of variation, --seed; variant i is the same for
every B) on the --accuracy preset with the given overrides; the wall time of the batch divided by B
is the per-variant time (goal on the CPU: at B = 64 at most half of the B = 1 time). Variants differ
in how hard their pull-offs are, so first the first --singles variants run alone, one at a time:
each size's row compares its per-variant time with the mean single-run time of those of them it
holds (the first min(B, --singles): ``over_singles``; below 1 the batch is worth it) and checks that its copies of those variants give
their single runs' P_max bit for bit and took as many solver iterations (``singles_match``; on a
GPU the block reductions sum a copy's DOFs in an order that depends on where it lies in the batch,
so expect round-off: ``singles_P_max_rel_diff`` is the largest relative difference). Also
reported: how many copies failed and which (``failed_variants``, their indices), the batch's
P_max range and the iterations of all its copies' solves (relaxation iterations, implicit steps,
Newton iterations; ``iterations_all_solves`` of ``spatula_pulloff.summary``: a jump's
bisection's failed solves included). With --bracket the
single runs are repeated after the batches (``singles_after``, and whether they repeat the first
runs' P_max and iterations: ``singles_repeat_match``) and ``over_singles`` compares with the mean of
both runs of each variant (``over_singles_first_pass``: with the first runs alone), so that a
machine whose speed drifts between the phases biases the ratio less. Writes
DIR/bench_spatula_batch.json after every run (``complete`` false until the last: an interrupted run
keeps what it finished) and prints a table.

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
    ap.add_argument("--solver", choices=["newton", "relax"],
                    help="the route: the preset's Newton route, or relaxation alone (default: the preset's)")
    ap.add_argument("--masses", choices=["diagonal", "blocks"],
                    help="the relaxation's fictitious masses (default: the preset's, diagonal)")
    ap.add_argument("--cv", type=positive(float, "--cv", zero_ok=True), default=0.05,
                    help="coefficient of variation of A_H and E among the variants")
    ap.add_argument("--seed", type=int, default=1, help="seed of the variants")
    ap.add_argument("--singles", type=positive(int, "--singles", zero_ok=True), default=4,
                    help="how many of the first variants also run alone, to compare the batches with (0: none)")
    ap.add_argument("--bracket", action="store_true",
                    help="run the single variants again after the batches and compare each batch with the mean "
                         "of both runs (a machine whose speed drifts between the phases)")
    return ap


def variants(n: int, cv: float, seed: int):
    from warpgecko.gecko.spatula import SpatulaParams

    rng = np.random.default_rng(seed)
    s = np.sqrt(np.log1p(cv * cv))
    base = SpatulaParams()
    z = np.exp(rng.normal(-0.5 * s * s, s, (n, 2)))  # lognormal, mean kept; row i is variant i for every n
    return [base.with_(A_H=float(base.A_H * a), E=float(base.E * e)) for a, e in z]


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
    over = {k: v for k, v in (("n_pad", args.n_pad), ("n_shaft", args.n_shaft), ("du", args.du), ("solver", args.solver),
                                      ("masses", args.masses)) if v is not None}
    # untimed: variant 0's whole pull-off loads every kernel module and cache the timed runs use (a
    # coarse pull-off does not reach all of them: the first timed run was slower, docs/benchmarks.md)
    run_batch(variants(1, args.cv, args.seed), args.accuracy, device=device, progress=False, **over)
    rows, singles = [], []

    def write(complete: bool) -> None:
        """What ran so far (each finished run is kept should a later one be interrupted or fail)."""
        with staged_output(args.out, "scenarios/bench_spatula_batch.py") as tmp:
            write_json(tmp / "bench_spatula_batch.json",
                       {"rows": rows, "singles": singles, "singles_after": singles_after, "complete": complete,
                        "sizes_asked": args.sizes,
                        "accuracy": args.accuracy, "overrides": over, "cv": args.cv, "seed": args.seed,
                        "environment": environment(str(device))})

    def timed(ps):
        t0 = time.perf_counter()
        out = run_batch(ps, args.accuracy, device=device, progress=not args.quiet, **over)
        return out, time.perf_counter() - t0

    def alone(into: list) -> None:
        """Run the first --singles variants alone, one at a time, into ``into``."""
        for i, p in enumerate(variants(args.singles, args.cv, args.seed)):
            (one,), wall = timed([p])
            into.append({"variant": i, "wall_s": wall, "status": one["status"], "reason": one["reason"][:200],
                         "P_max_nN": one.get("P_max_nN"), "iterations": one.get("iterations_all_solves")})
            print(f"variant {i} alone: {wall:8.1f} s" + (f", P_max {one['P_max_nN']:.4f} nN" if "P_max_nN" in one
                                                          else f", failed: {one['reason'][:120]}"), flush=True)
            write(complete=False)

    def single_s(n: int) -> float:
        """The mean single-run time of the first n variants (with --bracket, of both runs of each)."""
        runs = singles[:n] + singles_after[:n]
        return float(np.mean([s["wall_s"] for s in runs]))

    singles_after = []
    alone(singles)
    for i, B in enumerate(args.sizes):
        out, wall = timed(variants(B, args.cv, args.seed))
        ok = [r for r in out if r["status"] == "ok"]
        failed = [v for v, r in enumerate(out) if r["status"] != "ok"]  # the failed variants' indices
        P = [r["P_max_nN"] for r in ok]
        first = rows[0]["per_variant_s"] if rows else wall / B
        both = singles[:B]  # the variants of this batch that also ran alone
        rows.append({"B": B, "wall_s": wall, "per_variant_s": wall / B, "per_variant_over_first": wall / B / first,
                     "over_singles": wall / B / single_s(B) if both else None,
                     "singles_compared": len(both),
                     "singles_match": all((r.get("P_max_nN"), r.get("iterations_all_solves"))
                                          == (s["P_max_nN"], s["iterations"]) for r, s in zip(out, both))
                     if both else None,
                     "singles_P_max_rel_diff": max((abs(r["P_max_nN"] / s["P_max_nN"] - 1.0) for r, s in zip(out, both)
                                                    if r.get("P_max_nN") and s["P_max_nN"]), default=None),
                     "iterations_sum": sum(r["iterations_all_solves"] for r in ok),
                     "failed": len(failed),
                     "reasons": sorted({out[v]["reason"][:200] for v in failed}),
                     "failed_variants": failed,
                     "P_max_nN_min": min(P, default=None), "P_max_nN_max": max(P, default=None)})
        row = rows[-1]
        line = f"B={B:4d}: {wall:8.1f} s, {wall / B:7.2f} s per variant, {len(failed)} failed"
        line += f" (variants {', '.join(map(str, failed))})" if failed else ""
        line += f", P_max {min(P):.4f} .. {max(P):.4f} nN" if P else ""
        if both:
            diff = row["singles_P_max_rel_diff"]
            line += f"; {row['over_singles']:.2f}x the mean single run, the first {len(both)} " + (
                "equal to their single runs" if row["singles_match"] else "not bit for bit their single runs"
                + (f" (P_max to {diff:.1e} relative)" if diff is not None else ""))
        print(line, flush=True)
        write(complete=i == len(args.sizes) - 1 and not (args.bracket and singles))
    if args.bracket and singles:
        print("the single runs again:", flush=True)
        alone(singles_after)
        repeat = all((a["P_max_nN"], a["iterations"]) == (b["P_max_nN"], b["iterations"])
                     for a, b in zip(singles, singles_after))
        print("the single runs " + ("repeat" if repeat else "DO NOT repeat") + " their P_max and iterations",
              flush=True)
        for row in rows:
            row["singles_repeat_match"] = repeat
            row["over_singles_first_pass"] = row["over_singles"]
            row["over_singles"] = row["per_variant_s"] / single_s(row["B"])
            print(f"B={row['B']:4d}: {row['over_singles']:.2f}x the mean of both single runs "
                  f"(the first pass alone: {row['over_singles_first_pass']:.2f}x)", flush=True)
        write(complete=True)
    return 0


if __name__ == "__main__":
    sys.exit(run(main))

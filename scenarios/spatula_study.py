#!/usr/bin/env python
"""Spatula parameter study (issue 11): the pull-off of many spatula variants, a grid of parameter
values (--vary) or lognormal random draws (--random), in chunks of --batch variants, here or on
Dask workers (--dask-local, --scheduler).

Resumable: the spec goes to OUT/study.json and every finished chunk to OUT/chunks/chunk_NNNN.json
at once; the same command run again skips the finished chunks (a different study into the same
folder is refused). When all chunks are there it writes OUT/study.csv (one row per variant, failed
ones with their reason; study.parquet too when large and pyarrow is installed), OUT/tip_laws.json
(the fitted tip law of every spatula: scenarios/seta_pulloff.py --tip-variability OUT), OUT/
study_summary.json and the figures OUT/study_vs_<param>.png (P_max, release displacement and H_sp
against each varied parameter) and, for a random study, OUT/study_distribution.png (histogram and
CDF of P_max, the seta's upper bound, the tip laws). Exit codes: 0 done, 1 a chunk raised, 2 a bad
argument, 130/143 interrupted (finished chunks kept).

    python scenarios/spatula_study.py --out out/alpha --vary alpha_sp=30:90:13 --vary E=1,2,4
    python scenarios/spatula_study.py --out out/random --random 256 --seed 1 --cv A_H=0.1,E=0.2 --dask-local 2
"""
from __future__ import annotations

import argparse
import sys

from warpgecko.io import cli


def cv_list(text: str):
    """An argparse type: NAME=C[,NAME=C...], each C a coefficient of variation > 0."""
    out = []
    for item in (t for t in text.split(",") if t.strip()):
        name, sep, value = item.partition("=")
        try:
            c = float(value)
        except ValueError:
            c = None
        if not sep or c is None or not name.strip().isidentifier():
            raise argparse.ArgumentTypeError(f"--cv must be NAME=C[,NAME=C...] (e.g. A_H=0.1,E=0.2); got {text!r}")
        out.append((name.strip(), c))
    if not out:
        raise argparse.ArgumentTypeError(f"--cv must name at least one parameter; got {text!r}")
    return out


def parser():
    ap = cli.parser(__doc__)
    cli.add_common(ap, record=False)
    ap.add_argument("--vary", type=cli.assignment("--vary"), action="append", default=[], metavar="NAME=VALUES",
                    help="a grid parameter (SpatulaParams: nm, GPa, aJ, degrees; alpha_sp = alpha_sp_deg) with "
                         "start:stop:count or v1,v2,...; repeatable: every combination runs; default: none")
    ap.add_argument("--random", type=cli.positive(int, "--random"), metavar="N",
                    help="a random study of N variants (with --cv); default: none")
    ap.add_argument("--seed", type=cli.positive(int, "--seed", zero_ok=True), default=0,
                    help="seed of the random study's draws (numpy default_rng)")
    ap.add_argument("--cv", type=cv_list, action="append", default=[], metavar="NAME=C,...",
                    help="random study: each named parameter lognormal, mean = its base value (the paper's or "
                         "--param's), coefficient of variation C; default: none")
    ap.add_argument("--param", type=cli.assignment("--param"), action="append", default=[], metavar="NAME=VALUE",
                    help="a spatula parameter every variant shares (as spatula_pulloff.py --param); default: none")
    ap.add_argument("--batch", type=cli.positive(int, "--batch"), default=16,
                    help="variants per chunk: one call of spatula_batch.run_batch, one Dask task, one chunk file")
    ap.add_argument("--accuracy", choices=["fast", "default", "reference"], default="fast",
                    help="the spatula preset (warpgecko.gecko.presets; docs/accuracy.md)")
    ap.add_argument("--n-pad", type=cli.positive(int, "--n-pad"), help="pad elements (default: the preset's)")
    ap.add_argument("--n-shaft", type=cli.positive(int, "--n-shaft"), help="shaft elements (default: the preset's)")
    ap.add_argument("--du", type=cli.positive(float, "--du"), help="displacement step, nm (default: the preset's)")
    ap.add_argument("--solver", choices=["relax", "newton"], help="the solver route (default: the preset's, newton)")
    ap.add_argument("--batch-fn", metavar="MODULE:FUNCTION", default="warpgecko.gecko.spatula_batch:run_batch",
                    help="the function that runs a chunk, with the signature and results of "
                         "warpgecko.gecko.spatula_batch.run_batch (another protocol, a test double)")
    ap.add_argument("--dask-local", type=cli.positive(int, "--dask-local"), metavar="N",
                    help="run the chunks on a distributed.LocalCluster of N worker processes (needs "
                         "warpgecko[dask]); default: in this process")
    ap.add_argument("--scheduler", metavar="dask://HOST:PORT",
                    help="run the chunks on the Dask cluster of this scheduler (needs warpgecko[dask]; workers with "
                         "one thread each, warpgecko installed); default: in this process")
    return ap


def study_spec(ap, args):
    """The study the flags describe, every variant checked (exit 2 naming the flag otherwise)."""
    from warpgecko.study import spec

    if bool(args.vary) == bool(args.random):
        ap.error("give either --vary NAME=VALUES (a grid study) or --random N with --cv (a random study)")
    if args.vary and args.cv:
        ap.error("--cv belongs to a random study (--random N); a grid study takes --vary only")
    overrides = {k: getattr(args, k) for k in ("n_pad", "n_shaft", "du", "solver") if getattr(args, k) is not None}
    try:
        base = spec.base_params(args.param)
        if args.vary:
            return spec.grid_study(args.vary, base, args.accuracy, overrides, args.batch, args.batch_fn)
        return spec.random_study(args.random, args.seed, [c for cv in args.cv for c in cv], base, args.accuracy,
                                 overrides, args.batch, args.batch_fn)
    except (TypeError, ValueError) as err:
        msg = str(err)  # a variant out of range: name the flags that made it
        flags = ("--vary" if args.vary else "--random / --cv") + (" / --param" if args.param else "")
        ap.error(msg if msg.startswith("--") else f"{flags}: {msg}")


def main(argv=None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    if args.dask_local and args.scheduler:
        ap.error("--dask-local and --scheduler both choose the Dask cluster; give one")
    from warpgecko.study import runner, store

    if args.dask_local or args.scheduler:
        try:
            if args.scheduler:
                runner.scheduler_address(args.scheduler)
            runner.check_dask()
        except (RuntimeError, ValueError) as err:
            ap.error(f"{'--scheduler' if args.scheduler else '--dask-local'}: {err}")
    cli.start_warp(args.verbose)
    st = study_spec(ap, args)
    device = args.device
    if not (args.dask_local or args.scheduler):  # Dask workers resolve the device on their own machines
        from warpgecko.device import resolve_device

        try:
            device = resolve_device(args.device)
        except ValueError as err:
            ap.error(f"--device: {err}")
    try:
        resumed = store.open_study(args.out, st)
    except ValueError as err:
        ap.error(str(err))
    n_done = len(store.finished(args.out, st))
    print(f"spatula {st.kind} study: {len(st.variants)} variants of {', '.join(st.varied)} in {st.n_chunks} chunks of "
          f"{st.batch} ({st.accuracy} preset{', ' + str(st.overrides) if st.overrides else ''})"
          + (f"; resuming, {n_done} chunks finished" if resumed else ""), flush=True)
    try:
        run = runner.run_study(st, args.out, device, progress=not args.quiet, dask_local=args.dask_local,
                               scheduler=args.scheduler)
    except (KeyboardInterrupt, cli.Terminated) as err:
        kept = len(store.finished(args.out, st))
        print(f"\ninterrupted; {kept} of {st.n_chunks} chunks finished and kept in {args.out}/chunks: run the same "
              "command again to resume", file=sys.stderr)
        return 130 if isinstance(err, KeyboardInterrupt) else 143
    except RuntimeError as err:
        print(f"\nfailed: {err}", file=sys.stderr)
        return 1
    from warpgecko.study.results import write_results

    s = write_results(st, args.out, run, device)
    print(f"  {s['n_ok']} of {s['n_variants']} variants ok, {s['n_failed']} failed"
          + "".join(f"\n  {k:14s} {v['min']:.4g} .. {v['max']:.4g} (median {v['median']:.4g})"
                    for k, v in s["results"].items())
          + (f"\n  seta upper bound, each tip its own spatula: {s['seta']['upper_bound']['own_spatulae_uN']['median']:.3f}"
             f" uN (5-95 %: {s['seta']['upper_bound']['own_spatulae_uN']['q05']:.3f} .. "
             f"{s['seta']['upper_bound']['own_spatulae_uN']['q95']:.3f})" if "seta" in s else "")
          + f"\n  chunks computed now {len(run['computed'])}, reused {len(run['reused'])}, {run['wall_s']:.1f} s"
            f"   -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))

#!/usr/bin/env python
"""Seta pull-off (paper section 6, Figs. 8-11), the multiscale pipeline: the spatula pull-off gives
P(u) (fitted by piecewise polynomials), which acts at each of the seta's 256 tips; the seta's top
is pulled normal to the substrate until every tip has released.

Without --spatula DIR the spatula runs first (its results go to OUT/spatula); with it, the fitted
tip law stored in DIR/spatula_pulloff.json is reused. Writes OUT/seta_pulloff.json, .csv and .png;
with --record, a Rerun replay: per load step the seta as line strips (attached blue, released red),
the tips as points, the substrate, and P(u) and the number of attached tips as time series.

    python scenarios/seta_pulloff.py --out out/seta --record out/seta/seta.rrd
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from warpgecko.io.cli import device, positive

from spatula_pulloff import main as spatula_main


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--soft", action="store_true", help="the soft seta: D0 and heights x 1.5, radii and E / 1.5")
    ap.add_argument("--device", type=device, default="auto", help="cpu, cuda, cuda:N or auto")
    ap.add_argument("--solver", choices=["relax", "newton"], default="newton",
                    help="newton (default): each step relaxed to 1e-4 (through the jump-offs), then Newton; "
                         "relax: dynamic relaxation alone (viscous), the same P_max to 3e-7 but about 7x slower on "
                         "the stiff seta (docs/benchmarks.md)")
    ap.add_argument("--newton-first", type=positive(int, "--newton-first", zero_ok=True), default=0,
                    help="--solver newton: Newton iterations tried from the step's predictor before the "
                         "relaxation (default 0: none). 25 gave the same stiff-seta curve 2.4x faster, but on the "
                         "soft seta other release cascades than relaxation finds (docs/benchmarks.md)")
    ap.add_argument("--spatula", metavar="DIR", help="reuse the spatula result in DIR (spatula_pulloff.json)")
    ap.add_argument("--spatula-n-pad", type=positive(int, "--spatula-n-pad"), default=300,
                    help="pad elements of the spatula run when --spatula is not given")
    ap.add_argument("--du", type=positive(float, "--du"), default=None,
                    help="displacement step, nm (default 20 for the stiff seta, 100 for the soft one)")
    ap.add_argument("--u-max", type=positive(float, "--u-max"), default=None, help="largest displacement, nm")
    ap.add_argument("--n-per-branch", type=positive(int, "--n-per-branch"), default=5)
    ap.add_argument("--tol", type=positive(float, "--tol"), default=1e-6)
    ap.add_argument("--record", metavar="FILE.rrd", help="write a Rerun replay (needs rerun-sdk)")
    ap.add_argument("--quiet", action="store_true")
    return ap


def record(path, result, ss):
    from warpgecko.io.plots import branch_polylines, released_branches
    from warpgecko.io.recording import Recorder, log_seta_step

    tips0 = ss.seta.tip_nodes[0]
    with Recorder(path, application_id="warpgecko-seta") as rec:
        x0 = result.rows[0].state.positions()
        rec.substrate((x0[:, 0].min() - 5e3, x0[:, 0].max() + 5e3), (x0[:, 1].min() - 5e3, x0[:, 1].max() + 5e3))
        for k, r in enumerate(result.rows):
            x = r.state.positions()
            att = ss.tips.attached(r.state)
            log_seta_step(rec, k, r.u, r.P, r.n_attached, branch_polylines(ss.seta, x),
                          released_branches(ss.seta, att), x[tips0], att)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    import warp as wp

    wp.config.quiet = True
    from warpgecko import Relaxation, RelaxThenNewton
    from warpgecko.device import resolve_device
    from warpgecko.io.outputs import environment, staged_output, write_csv, write_json
    from warpgecko.io.plots import seta_figure
    from warpgecko.gecko import paper
    from warpgecko.gecko.seta import SetaParams
    from warpgecko.gecko.seta_pulloff import SetaConfig, SetaPulloff, build_seta_scene, csv_rows, summary
    from warpgecko.gecko.tip_law import TipLaw

    try:
        device = resolve_device(args.device)
        if args.record and not args.record.endswith(".rrd"):
            raise ValueError(f"--record must name a .rrd file; got {args.record!r}")
        if args.spatula and not (Path(args.spatula) / "spatula_pulloff.json").is_file():
            raise ValueError(f"--spatula {args.spatula!r} holds no spatula_pulloff.json")
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    out_dir = Path(args.out)
    spatula_dir = Path(args.spatula) if args.spatula else out_dir / "spatula"
    if not args.spatula:
        rc = spatula_main(["--out", str(spatula_dir), "--device", args.device, "--n-pad", str(args.spatula_n_pad)]
                          + (["--quiet"] if args.quiet else []))
        if rc:
            return rc
    with open(spatula_dir / "spatula_pulloff.json") as fh:
        spatula = json.load(fh)
    law = TipLaw.from_dict(spatula["tip_law"])
    params = SetaParams(H_sp=spatula["H_sp_nm"], n_per_branch=args.n_per_branch)
    if args.soft:
        params = params.soft()
    du = args.du or (100.0 if args.soft else 20.0)
    u_max = args.u_max or (60000.0 if args.soft else 10000.0)
    t0 = time.perf_counter()
    with staged_output(out_dir) as tmp:
        ss = build_seta_scene(params, law, device=device)
        solver = Relaxation(ss.scene, method="viscous", tol=args.tol)
        if args.solver == "newton":  # every step relaxed loosely, then solved by Newton
            solver = RelaxThenNewton.on(ss.scene, tol=args.tol, newton_first=args.newton_first)
        result = SetaPulloff(ss, solver, SetaConfig(du=du, u_max=u_max), progress=not args.quiet).run()
        wall = time.perf_counter() - t0
        out = summary(result, ss, law)
        out.update({"soft": args.soft, "solver": args.solver, "device": device, "wall_s": wall, "du_nm": du,
                    "newton_first": args.newton_first if args.solver == "newton" else None,
                    "relaxation_tol": args.tol, "spatula": str(spatula_dir),
                    "spatula_H_sp_nm": spatula["H_sp_nm"], "params": asdict(params),
                    "paper": paper.seta(args.soft),
                    "environment": environment(device)})
        pull = result.pull_rows()
        i_max = int(np.argmax([r.P for r in pull]))
        # C: the partly released seta at the maximum (or the first partly released one after it)
        c = next((r for r in pull[i_max:] if 0 < r.n_attached < out["n_tips"]), pull[i_max])
        picks = {"A": result.rows.index(pull[0]), "C": result.rows.index(c)}
        write_json(tmp / "seta_pulloff.json", out)
        write_csv(tmp / "seta_pulloff.csv", csv_rows(result))
        seta_figure(result, ss, picks, tmp / "seta_pulloff.png",
                    title=f"{'soft' if args.soft else 'stiff'} seta pull-off: P_max = {out['P_max_uN']:.3f} uN at "
                          f"u = {out['u_at_P_max_um']:.2f} um ({out['n_attached_at_P_max']} of 256 tips attached)")
        if args.record:
            record(tmp / Path(args.record).name, result, ss)
    if args.record:
        Path(args.record).parent.mkdir(parents=True, exist_ok=True)
        (out_dir / Path(args.record).name).replace(args.record)
    kind = "soft" if args.soft else "stiff"
    print(f"{kind} seta pull-off ({device}, {args.solver}):")
    for k in ("P_max_uN", "u_at_P_max_um", "n_attached_at_P_max", "n_tips_pushed_at_P_max", "upper_bound_uN",
              "L_se_um", "L_sh_um"):
        ref = out["paper"].get(k)
        print(f"  {k:22s} {out[k]:10.4g}" + (f"   (paper {ref})" if ref else ""))
    print(f"  wall time              {wall:10.1f} s   -> {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

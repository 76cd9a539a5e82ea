#!/usr/bin/env python
"""Spatula pull-off (paper section 5, Fig. 7): approach, state B, push to A, pull through the
maximum and the jump-off C to the released state E, push back through the jump-to-contact D to B.

Writes DIR/spatula_pulloff.json (the paper's numbers, the fitted tip law for the seta, settings,
versions, wall time), DIR/spatula_pulloff.csv (one row per equilibrium or jump), and
DIR/spatula_pulloff.png (P(u) with A-E beside the deformed spatula at A-E, to scale); with
--record, a Rerun recording with a load-step timeline.

    python scenarios/spatula_pulloff.py --out out/spatula
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from warpgecko.io.cli import device, positive


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--device", type=device, default="auto", help="cpu, cuda, cuda:N or auto (cuda when available)")
    ap.add_argument("--solver", choices=["relax", "newton"],
                    help="relax: dynamic relaxation; newton: Newton from the step's predictor, else the step "
                         "relaxed to 1e-4, then Newton; relaxation where Newton fails (jumps). Default: the preset's")
    ap.add_argument("--tangent", choices=["effects", "exact"],
                    help="Newton's tangent: each effect's own (paper adhesion: the paper's approximate tangent, "
                         "eqs. 25-29, linear convergence) or the exact Jacobian of the same residual (quadratic "
                         "convergence). Default: the preset's")
    ap.add_argument("--newton-first", type=positive(int, "--newton-first", zero_ok=True),
                    help="--solver newton: Newton iterations tried before the relaxation of each step "
                         "(0: none). Default: the preset's")
    ap.add_argument("--method", choices=["viscous", "kinetic", "fire"], help="relaxation damping (default: the preset's)")
    ap.add_argument("--adhesion", choices=["paper", "consistent"], default="paper")
    ap.add_argument("--quadrature", choices=["exact", "gauss"], default="exact")
    ap.add_argument("--accuracy", choices=["fast", "default", "reference"], default="default",
                    help="preset of mesh, tolerance and step (warpgecko.gecko.presets; measured in docs/accuracy.md)")
    ap.add_argument("--n-pad", type=positive(int, "--n-pad"), help="pad elements (paper: 300)")
    ap.add_argument("--n-shaft", type=positive(int, "--n-shaft"), help="shaft elements (paper: 35)")
    ap.add_argument("--du", type=positive(float, "--du"), help="displacement step, nm")
    ap.add_argument("--tol", type=positive(float, "--tol"), help="relaxation tolerance on the residual, relative to 1 nN")
    ap.add_argument("--newton-check", action="store_true",
                    help="recompute every stable equilibrium with Newton and report the largest difference in P")
    ap.add_argument("--record", metavar="FILE.rrd", help="write a Rerun recording (needs rerun-sdk)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    return ap


def record(path, result, sp):
    """One load step per recorded equilibrium: centreline coloured by traction, P and u."""
    from warpgecko.io.recording import Recorder, log_spatula_step

    n = len(sp.S)
    with Recorder(path, application_id="warpgecko-spatula") as rec:
        xs = np.array([r.state.positions()[:n, 0] for r in result.rows])
        rec.substrate((xs.min() - 100, xs.max() + 100), (-150.0, 150.0))
        T_lim = 0.0
        tractions = []
        for r in result.rows:
            _, T = sp.adhesion.pad_state(r.state)
            seg = np.zeros(n - 1)
            seg[: T.shape[0]] = T.mean(axis=1)
            tractions.append(seg)
            T_lim = max(T_lim, float(np.abs(seg).max()))
        for k, (r, seg) in enumerate(zip(result.rows, tractions)):
            log_spatula_step(rec, k, result.u(r), r.P, r.state.positions()[:n], seg, (-T_lim, T_lim))


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    from warpgecko.gecko import paper
    from warpgecko.gecko.presets import spatula_preset

    for key, value in spatula_preset(args.accuracy).items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    import warp as wp

    wp.config.quiet = True
    from warpgecko import Newton, Relaxation, RelaxThenNewton
    from warpgecko.device import resolve_device
    from warpgecko.io.outputs import environment, staged_output, write_csv, write_json
    from warpgecko.io.plots import spatula_figure
    from warpgecko.gecko.spatula_pulloff import Pulloff, PulloffConfig, csv_rows, newton_check, summary
    from warpgecko.gecko.spatula import SpatulaParams, build_spatula
    from warpgecko.gecko.tip_law import TipLaw

    try:
        device = resolve_device(args.device)
        params = SpatulaParams(n_pad=args.n_pad, n_shaft=args.n_shaft, adhesion=args.adhesion,
                               quadrature=args.quadrature)
        if args.record and not args.record.endswith(".rrd"):
            raise ValueError(f"--record must name a .rrd file; got {args.record!r}")
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    with staged_output(args.out) as tmp:
        sp = build_spatula(params, device=device)
        solver = Relaxation(sp.scene, method=args.method, tol=args.tol)
        if args.solver == "newton":  # every step relaxed loosely, then solved by Newton
            solver = RelaxThenNewton.on(sp.scene, method=args.method, tol=args.tol, tangent=args.tangent,
                                        newton_first=args.newton_first)
        result = Pulloff(sp, solver, config=PulloffConfig(du=args.du), progress=not args.quiet).run()
        wall = time.perf_counter() - t0
        out = summary(result, sp)
        law = TipLaw.from_pulloff(result)
        out.update({"solver": args.solver, "relaxation_method": args.method, "relaxation_tol": args.tol,
                    "device": device, "wall_s": wall, "newton_tangent": args.tangent,
                    "newton_first": args.newton_first if args.solver == "newton" else None, "du_nm": args.du,
                    "accuracy": args.accuracy, "paper": dict(paper.SPATULA),
                    "tip_law": law.to_dict(), "params": params.as_dict(), "environment": environment(device)})
        if args.newton_check:
            chk = newton_check(result, Newton(sp.scene, max_iter=100), sp.adhesion)
            rates = chk[np.isfinite(chk[:, 3]), 3]
            worst = int(np.argmax(np.abs(chk[:, 1] - chk[:, 2])))
            out["newton_check"] = {"rows": len(chk), "max_abs_dP_nN": float(np.abs(chk[:, 1] - chk[:, 2]).max()),
                                   "max_abs_dP_at_u_nm": float(chk[worst, 0]),
                                   "max_rel_dP": float(np.abs(chk[:, 1] - chk[:, 2]).max() / out["P_max_nN"]),
                                   "tangent": "effects (the paper's for --adhesion paper)",
                                   "order_of_convergence_median": float(np.median(rates)) if rates.size else None,
                                   "solves_showing_an_order": int(rates.size),
                                   "rows_recomputed_with_exact_tangent": [float(u) for u in chk[chk[:, 4] > 0, 0]],
                                   # the same measure without those rows (next to a fold the equilibrium is
                                   # sensitive to the residual left by the relaxation's tolerance)
                                   "max_rel_dP_off_folds": float(np.abs(chk[chk[:, 4] == 0, 1] - chk[chk[:, 4] == 0, 2])
                                                                 .max(initial=0.0) / out["P_max_nN"])}
        write_json(tmp / "spatula_pulloff.json", out)
        write_csv(tmp / "spatula_pulloff.csv", csv_rows(result))
        spatula_figure(result, sp, tmp / "spatula_pulloff.png",
                       title=f"spatula pull-off ({args.adhesion} adhesion, {params.n_pad}+{params.n_shaft} elements, "
                             f"{args.solver}): P_max = {out['P_max_nN']:.2f} nN")
        if args.record:
            staged = tmp / Path(args.record).name
            record(staged, result, sp)
    if args.record:
        Path(args.record).parent.mkdir(parents=True, exist_ok=True)
        (Path(args.out) / Path(args.record).name).replace(args.record)
    print(f"spatula pull-off ({device}, {args.solver}, {args.adhesion}, {params.n_pad}+{params.n_shaft} elements):")
    for k in ("P_max_nN", "u_at_P_max_nm", "u_jump_off_nm", "u_release_nm", "H_sp_nm", "pad_area_um2",
              "rigid_pulloff_uN"):
        ref = paper.SPATULA.get(k)
        print(f"  {k:18s} {out[k]:10.4g}" + (f"   (paper {ref})" if ref else ""))
    print(f"  wall time          {wall:10.1f} s   -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

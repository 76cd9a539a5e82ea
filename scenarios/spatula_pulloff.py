#!/usr/bin/env python
"""Spatula pull-off (paper section 5, Fig. 7): approach, state B, push to A, pull through the
maximum and the jump-off C to the released state E, push back through the jump-to-contact D to B.

Writes DIR/spatula_pulloff.json (the paper's numbers, the fitted tip law for the seta, settings,
versions, wall time), DIR/spatula_pulloff.csv (one row per equilibrium or jump marker, column
'kind'), and DIR/spatula_pulloff.png (P(u) with A-E beside the deformed spatula at A-E, to scale);
with --record, a Rerun replay (P against u per branch, the centreline coloured by the traction); with
--continuation, DIR/spatula_continuation.{json,csv,png} (the S-shaped path through both folds).
Exit codes: 0 done, 1 a solver failed, 2 a bad argument, 130/143 interrupted (nothing written).

    python scenarios/spatula_pulloff.py --out out/spatula
    python scenarios/spatula_pulloff.py --out out/fast --accuracy fast --param A_H=0.12
"""
from __future__ import annotations

import sys

from warpgecko.io import cli


def parser():
    from warpgecko.gecko.presets import spatula_preset

    ap = cli.parser(__doc__)
    cli.add_common(ap)
    ap.add_argument("--accuracy", choices=["fast", "default", "reference"], default="default",
                    help="preset of mesh, step and solver route (warpgecko.gecko.presets; measured in "
                         "docs/accuracy.md): fast 150 + 35 elements, default 300 + 35 (the paper's), reference 600 + 70")
    ap.add_argument("--adhesion", choices=["paper", "consistent"], default="paper",
                    help="the pad's adhesion law: the paper's (eqs. 21-29, its approximate tangent) or the consistent "
                         "variant (the same law with its dependence on the pad's orientation)")
    ap.add_argument("--quadrature", choices=["exact", "gauss"], default="exact",
                    help="integration of the adhesion over a pad element: closed form, or Gauss points")
    ap.add_argument("--n-pad", type=cli.positive(int, "--n-pad"), help="pad elements (default: the preset's; paper: 300)")
    ap.add_argument("--n-shaft", type=cli.positive(int, "--n-shaft"),
                    help="shaft elements (default: the preset's; paper: 35)")
    ap.add_argument("--param", type=cli.assignment("--param"), action="append", default=[], metavar="NAME=VALUE",
                    help="set any spatula parameter but the mesh (warpgecko.gecko.spatula.SpatulaParams, units there: nm, "
                         "GPa, aJ, degrees; the mesh: --n-pad, --n-shaft), e.g. --param E=3 --param alpha_sp_deg=45; repeatable; default: none")
    ap.add_argument("--du", type=cli.positive(float, "--du"), help="displacement step, nm (default: the preset's, 2 nm)")
    ap.add_argument("--solver", choices=["relax", "newton"],
                    help="relax: dynamic relaxation at every step; newton: Newton from the step's predictor, else the "
                         "step relaxed to 1e-4, then Newton; relaxation where Newton fails (jumps). Default: the "
                         "preset's (newton)")
    ap.add_argument("--method", choices=["viscous", "kinetic", "fire"],
                    help="relaxation damping (default: the preset's, viscous)")
    ap.add_argument("--masses", choices=["diagonal", "blocks"],
                    help="the relaxation's fictitious masses: diagonal (scalar Gershgorin masses, Underwood's) or "
                         "blocks (3x3 block Jacobi of the tangent; see docs/benchmarks.md for where it helps). "
                         "Default: the preset's (diagonal)")
    ap.add_argument("--tol", type=cli.positive(float, "--tol"),
                    help="relaxation tolerance on the residual, relative to 1 nN (default: the preset's, 1e-6)")
    ap.add_argument("--tangent", choices=["effects", "exact"],
                    help="Newton's tangent: each effect's own (paper adhesion: the paper's approximate tangent, "
                         "eqs. 25-29, linear convergence) or the exact Jacobian of the same residual (quadratic "
                         "convergence). Default: the preset's (exact)")
    ap.add_argument("--newton-first", type=cli.positive(int, "--newton-first", zero_ok=True),
                    help="--solver newton: Newton iterations tried before the relaxation of each step (0: none). "
                         "Default: the preset's (25)")
    cli.add_implicit_steps(ap, preset=spatula_preset("default")["implicit_steps"])
    ap.add_argument("--continuation", action="store_true",
                    help="also trace the S-shaped equilibrium path from C through the unstable branch to D by "
                         "arc-length continuation (folds to 1e-3 nm, energy barriers, hysteresis): writes "
                         "DIR/spatula_continuation.{json,csv,png} (off by default)")
    ap.add_argument("--newton-check", action="store_true",
                    help="recompute every stable equilibrium with Newton and report the largest difference in P "
                         "(off by default)")
    return ap


def settings_of(args) -> dict:
    """The preset of --accuracy with the flags that change it."""
    from warpgecko.gecko.presets import spatula_settings

    keys = ("n_pad", "n_shaft", "du", "solver", "method", "masses", "tol", "tangent", "newton_first", "implicit_steps")
    return spatula_settings(args.accuracy, **{k: getattr(args, k) for k in keys if getattr(args, k) is not None})


def main(argv=None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    cli.check_out(ap, args.out)
    cli.check_record(ap, args.record, args.out)
    settings = settings_of(args)
    cli.start_warp(args.verbose)
    cli.import_rerun(ap, args.record)
    from warpgecko.device import resolve_device
    from warpgecko.gecko.multiscale import spatula_pulloff
    from warpgecko.io.outputs import staged_output
    from warpgecko.io.results import spatula_report, write_spatula

    params = cli.spatula_params(ap, settings, args.param, adhesion=args.adhesion, quadrature=args.quadrature)
    try:
        device = resolve_device(args.device)
    except ValueError as err:
        ap.error(f"--device: {err}")
    with staged_output(args.out, "scenarios/spatula_pulloff.py") as tmp:
        run = spatula_pulloff(params, settings, device=device, progress=not args.quiet,
                              check_with_newton=args.newton_check, continuation=args.continuation)
        write_spatula(run, tmp, record=tmp.file(args.record) if args.record else None)
    print("\n".join(spatula_report(run.summary)) + f"   -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))

#!/usr/bin/env python
"""Seta pull-off (paper section 6, Figs. 8-11), the multiscale pipeline: the spatula pull-off gives
P(u) (fitted by piecewise polynomials), which acts at each of the seta's 256 tips; the seta's top
is pulled normal to the substrate until every tip has released.

Without --spatula DIR the spatula runs first (warpgecko.gecko.multiscale; its results go to
OUT/spatula, with --spatula-accuracy and --spatula-param setting any of its parameters); with it,
the fitted tip law stored in DIR/spatula_pulloff.json is reused; with --tip-variability STUDY_DIR
each tip carries the law of its own spatula, drawn from the spatulae of a study
(scenarios/spatula_study.py). Writes OUT/seta_pulloff.json, .csv
(column 'kind': equilibrium or cascade state) and .png; with --record, a Rerun replay: per row the
seta (attached branches blue, released red, tips), P (uN) against u and the attached tips, on the
timelines load_step and u_nm. Exit codes: 0 done, 1 a solver failed, 2 a bad argument, 130/143
interrupted (nothing written).

    python scenarios/seta_pulloff.py --out out/seta --record out/seta/seta.rrd
    python scenarios/seta_pulloff.py --out out/coarse --spatula out/seta/spatula --n-per-branch 2 --du 50
    python scenarios/seta_pulloff.py --out out/varied --tip-variability out/random --tip-seed 1
"""
from __future__ import annotations

import sys

from warpgecko.io import cli


def parser():
    from warpgecko.gecko.presets import seta_preset

    ap = cli.parser(__doc__)
    cli.add_common(ap)
    ap.add_argument("--soft", action="store_true",
                    help="the soft seta: D0 and heights x 1.5, radii and E / 1.5 (default: the stiff seta)")
    ap.add_argument("--du", type=cli.positive(float, "--du"),
                    help="displacement step, nm (default: 20 for the stiff seta, 100 for the soft one)")
    ap.add_argument("--u-max", type=cli.positive(float, "--u-max"),
                    help="largest displacement, nm; the run fails if a tip is still attached there (default: 10000 "
                         "for the stiff seta, 60000 for the soft one)")
    ap.add_argument("--n-per-branch", type=cli.positive(int, "--n-per-branch"), default=5,
                    help="rod elements per branch of the seta (the paper: 5, 341 branches)")
    ap.add_argument("--solver", choices=["relax", "newton"], default="newton",
                    help="newton: Newton from each step's predictor (the continuation of the step's branch); the "
                         "jumps (a fold inside the step, the release cascades) by the implicit pseudo-time "
                         "relaxation to 1e-4, then Newton; relax: dynamic relaxation alone (viscous), slower on the "
                         "CPU and at some steps off the continuation (docs/benchmarks.md)")
    ap.add_argument("--tol", type=cli.positive(float, "--tol"), default=1e-6,
                    help="relaxation tolerance on the residual, relative to the spatula's P_max")
    ap.add_argument("--newton-first", type=cli.positive(int, "--newton-first", zero_ok=True), default=0,
                    help="--solver newton: Newton iterations tried from the step's predictor before the relaxation "
                         "at every solve, also after the first tip switches (0: none; docs/benchmarks.md compares)")
    ap.add_argument("--newton-first-step", type=cli.positive(int, "--newton-first-step", zero_ok=True),
                    help="--solver newton: Newton iterations tried first at the first solve of every step, not in "
                         "the release cascades (0: none; default: the preset's, 25)")
    cli.add_implicit_steps(ap, preset=seta_preset()["implicit_steps"])
    ap.add_argument("--check-stability", action="store_true",
                    help="count the negative eigenvalues of the tangent at every recorded equilibrium (0: stable; "
                         "a column of the CSV, the counts of saddles in the JSON; one sparse factorization a solve)")
    ap.add_argument("--spatula", metavar="DIR",
                    help="reuse the spatula result in DIR (its spatula_pulloff.json with the fitted tip law); "
                         "default: run the spatula first, into OUT/spatula")
    ap.add_argument("--tip-variability", metavar="STUDY_DIR",
                    help="each of the 256 tips carries its own spatula's law, drawn with replacement from the "
                         "spatulae of the finished study in STUDY_DIR (scenarios/spatula_study.py; its "
                         "tip_laws.json); the seta stands on their mean H_sp, each tip starting at its own state B; "
                         "default: every tip the same spatula")
    ap.add_argument("--tip-seed", type=cli.positive(int, "--tip-seed", zero_ok=True), default=0,
                    help="--tip-variability: seed of the draw of the tips' spatulae (numpy default_rng)")
    ap.add_argument("--spatula-accuracy", choices=["fast", "default", "reference"], default="default",
                    help="the spatula run's preset (as spatula_pulloff.py --accuracy)")
    ap.add_argument("--spatula-n-pad", type=cli.positive(int, "--spatula-n-pad"),
                    help="pad elements of the spatula run (default: its preset's, 300)")
    ap.add_argument("--spatula-param", type=cli.assignment("--spatula-param"), action="append", default=[],
                    metavar="NAME=VALUE",
                    help="set any parameter of the spatula run but its mesh (warpgecko.gecko.spatula.SpatulaParams: nm, "
                         "GPa, aJ, degrees, adhesion=paper|consistent, ...; the mesh: --spatula-n-pad); repeatable; default: none")
    return ap


def main(argv=None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    cli.check_out(ap, args.out)
    cli.check_record(ap, args.record, args.out)
    if args.spatula and (args.spatula_param or args.spatula_n_pad):
        ap.error("--spatula-param and --spatula-n-pad set the spatula run, which --spatula replaces; give one or the other")
    if args.tip_variability and (args.spatula or args.spatula_param or args.spatula_n_pad):
        ap.error("--tip-variability takes the tips' laws from a study, which replaces the spatula run of --spatula, "
                 "--spatula-param and --spatula-n-pad; give one or the other")
    from warpgecko.gecko.presets import seta_preset, spatula_settings

    settings = dict(seta_preset(args.soft), solver=args.solver, tol=args.tol, newton_first=args.newton_first)
    settings.update({k: v for k, v in (("du", args.du), ("u_max", args.u_max),
                                       ("newton_first_step", args.newton_first_step),
                                       ("implicit_steps", args.implicit_steps)) if v is not None})
    stored = cli.read_spatula(ap, args.spatula) if args.spatula else None
    if stored is not None:
        cli.check_u_max(ap, settings["u_max"], stored["law"], stored["path"])
    tips = None
    if args.tip_variability:
        from warpgecko.gecko.seta import N_TIPS
        from warpgecko.gecko.tip_law import draw_tip_laws

        study = cli.read_tip_variability(ap, args.tip_variability)
        tips = draw_tip_laws(study["entries"], N_TIPS, args.tip_seed)
        cli.check_u_max(ap, settings["u_max"], tips["laws"], study["path"])
    cli.start_warp(args.verbose)
    cli.import_rerun(ap, args.record)
    from warpgecko.device import resolve_device
    from warpgecko.gecko import multiscale
    from warpgecko.io.outputs import staged_output
    from warpgecko.io.results import seta_report, spatula_report, write_seta, write_spatula

    sp_settings = spatula_settings(args.spatula_accuracy,
                                   **({"n_pad": args.spatula_n_pad} if args.spatula_n_pad else {}))
    sp_params = None if stored or tips else cli.spatula_params(ap, sp_settings, args.spatula_param, flag="--spatula-param")
    try:
        device = resolve_device(args.device)
    except ValueError as err:
        ap.error(f"--device: {err}")
    with staged_output(args.out, "scenarios/seta_pulloff.py") as tmp:
        law_of_tip, source = None, {}
        if tips is not None:
            law, H_sp, law_of_tip = tips["laws"], tips["H_sp_nm"], tips["law_of_tip"]
            source = {"tip_variability": args.tip_variability, "tip_seed": args.tip_seed,
                      "tip_variants": tips["variant_of_tip"], "n_distinct_tip_laws": len(law)}
        elif stored is None:
            sp = multiscale.spatula_pulloff(sp_params, sp_settings, device=device, progress=not args.quiet)
            write_spatula(sp, tmp / "spatula")
            print("\n".join(spatula_report(sp.summary)), flush=True)
            cli.check_u_max(ap, settings["u_max"], sp.law, "the spatula run")
            law, H_sp, source = sp.law, sp.summary["H_sp_nm"], {"spatula": f"{args.out}/spatula"}
        else:
            law, H_sp, source = stored["law"], stored["H_sp_nm"], {"spatula": args.spatula}
        params = multiscale.seta_params(H_sp, args.soft, n_per_branch=args.n_per_branch)
        run = multiscale.seta_pulloff(params, law, settings, device=device, progress=not args.quiet,
                                      source={**source, "spatula_H_sp_nm": H_sp}, law_of_tip=law_of_tip,
                                      check_stability=args.check_stability)
        write_seta(run, tmp, record=tmp.file(args.record) if args.record else None)
    print("\n".join(seta_report(run.summary)) + f"   -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))

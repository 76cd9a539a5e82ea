#!/usr/bin/env python
"""What accuracy costs in time: the spatula pull-off (approach, B, pull through the maximum and the
jump-off to release) for one setting at a time around the default, against the finest Newton
reference (on the finest mesh, by the route of the `reference` preset: Newton with the exact
tangent of the same residual, from the implicit pseudo-time relaxation's state where Newton alone
fails; explicit relaxation where Newton fails, e.g. next to a jump).

Sweeps: pad mesh (--meshes), relaxation tolerance (--tols, at 300 pad elements), relaxation
variant (kinetic / viscous / FIRE), Newton on each mesh, and float32 where it is offered (its
round-off floor decides). Each run records the error in P_max and in the jump-off displacement,
the wall time and the iterations. Writes DIR/accuracy_vs_time.csv (one row per run),
DIR/accuracy_vs_time.json and DIR/accuracy_vs_time.png (error against time, one marker per run);
the CSV and JSON after every run (``complete`` false until the last; the plot and the --merge rows
come with the last), so that an interrupted sweep keeps the runs it finished.

    python scenarios/accuracy_vs_time.py --out out/accuracy --device cuda
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from warpgecko.io import cli

FAMILIES = ("mesh", "newton", "tolerance", "variant", "float32", "preset")


def parser():
    ap = cli.parser(__doc__)
    cli.add_common(ap, record=False)
    ap.add_argument("--meshes", type=cli.positive_list(int, "--meshes"), default=[75, 150, 300, 600],
                    help="pad elements of the mesh sweep, comma-separated")
    ap.add_argument("--reference-mesh", type=cli.positive(int, "--reference-mesh"),
                    help="pad elements of the Newton reference (default: the finest of --meshes)")
    ap.add_argument("--tols", type=cli.positive_list(float, "--tols"), default=[1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8],
                    help="relaxation tolerances of the tolerance sweep (residual relative to 1 nN), comma-separated")
    ap.add_argument("--tol-mesh", type=cli.positive(int, "--tol-mesh"), default=300,
                    help="pad elements of the tolerance and variant sweeps")
    ap.add_argument("--methods", type=cli.subset("--methods", ("kinetic", "viscous", "fire")),
                    default=["kinetic", "viscous", "fire"], help="relaxation variants of the variant sweep, comma-separated")
    ap.add_argument("--du", type=cli.positive(float, "--du"), default=2.0,
                    help="displacement step of the sweeps, nm (a preset runs with its own)")
    ap.add_argument("--newton-meshes", type=cli.positive_list(int, "--newton-meshes"),
                    help="pad elements of the Newton sweep, comma-separated (default: --meshes)")
    ap.add_argument("--float32", action=argparse.BooleanOptionalAction, default=True,
                    help="also run the relaxation in float32 at --tol-mesh")
    ap.add_argument("--presets", type=cli.subset("--presets", ("fast", "default", "reference"), empty_ok=True),
                    default=["fast", "default", "reference"],
                    help="named presets (warpgecko.gecko.presets) to run as they are, comma-separated; '' for none")
    ap.add_argument("--families", type=cli.subset("--families", FAMILIES, empty_ok=True), default=list(FAMILIES),
                    help="which sweeps to run, comma-separated ('' for none)")
    ap.add_argument("--reference-from", metavar="JSON",
                    help="take the reference from an earlier run's accuracy_vs_time.json instead of running it "
                         "(default: run it)")
    ap.add_argument("--merge", nargs="*", default=[], metavar="JSON",
                    help="add the rows of earlier runs (their accuracy_vs_time.json, same device) to this one's, "
                         "but for the settings this run ran again; default: none")
    return ap


def run_one(setting, device, du, progress):
    """One pull-off to release; returns the row of measurements. A setting's own ``du`` (a preset's)
    overrides the sweep's."""
    from warpgecko.gecko.spatula import SpatulaParams, build_spatula
    from dataclasses import replace

    from warpgecko.gecko.spatula_pulloff import Pulloff, config_for, summary
    from warpgecko.solvers.route import route_settings, solver_route

    n_pad = setting["n_pad"]
    n_shaft = setting.get("n_shaft") or max(35, int(round(35 * n_pad / 300)))
    du = setting.get("du", du)
    row = dict(setting, n_shaft=n_shaft, device=device, du_nm=du)
    t0 = time.perf_counter()
    try:
        sp = build_spatula(SpatulaParams(n_pad=n_pad, n_shaft=n_shaft), dtype=setting["dtype"], device=device)
        relax = solver_route(sp.scene, **route_settings(setting))
        config = replace(config_for(du, setting["solver"]), push_back=False)  # the scenarios' protocol, to release
        res = Pulloff(sp, relax, config=config, progress=progress).run()
        s = summary(res, sp)
        row.update(ok=True, P_max_nN=s["P_max_nN"], u_jump_off_nm=s["u_jump_off_nm"], u_at_P_max_nm=s["u_at_P_max_nm"],
                   H_sp_nm=s["H_sp_nm"], iterations=s["iterations_total"], solves=s["n_rows"], message="")
    except Exception as exc:  # a setting that cannot run is a result, reported as such
        row.update(ok=False, P_max_nN=None, u_jump_off_nm=None, u_at_P_max_nm=None, H_sp_nm=None, iterations=None,
                   solves=None, message=f"{type(exc).__name__}: {exc}")
    row["wall_s"] = time.perf_counter() - t0
    return row


def main(argv=None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    cli.check_out(ap, args.out)
    for path in [args.reference_from, *args.merge]:
        if path is not None and not Path(path).is_file():
            ap.error(f"{'--reference-from' if path == args.reference_from else '--merge'} {path}: no such file")
    cli.start_warp(args.verbose)
    from warpgecko.device import resolve_device
    from warpgecko.gecko.presets import spatula_preset
    from warpgecko.io.outputs import environment, staged_output, write_csv, write_json
    from warpgecko.solvers.route import route_settings

    try:
        device = resolve_device(args.device)
    except ValueError as err:
        ap.error(f"--device: {err}")
    ref_mesh = args.reference_mesh or max(args.meshes)
    base = {"solver": "relax", "method": "viscous", "tol": 1e-6, "dtype": "float64"}
    # the reference solves by the `reference` preset's route on the reference mesh: Newton with the strict
    # explicit relaxation alone at a first touch stops as "too slow" there (docs/accuracy.md)
    plan = [dict(base, family="reference", **route_settings(spatula_preset("reference")), n_pad=ref_mesh)]
    plan += [dict(base, family="mesh", n_pad=n) for n in args.meshes]
    plan += [dict(base, family="newton", solver="newton", n_pad=n) for n in (args.newton_meshes or args.meshes)
             if n != ref_mesh]
    plan += [dict(base, family="tolerance", n_pad=args.tol_mesh, tol=t) for t in args.tols if t != base["tol"]]
    plan += [dict(base, family="variant", n_pad=args.tol_mesh, method=m) for m in args.methods
             if m != base["method"]]
    if args.float32:
        plan += [dict(base, family="float32", n_pad=args.tol_mesh, dtype="float32")]
    for name in args.presets:
        plan += [dict(base, family="preset", preset=name, **spatula_preset(name))]
    plan = [s for s in plan if s["family"] == "reference" or s["family"] in args.families]
    runs = []  # the reference, then one row per setting run here
    if args.reference_from:
        with open(args.reference_from) as fh:
            runs.append(json.load(fh)["reference"])
        plan = plan[1:]

    def table(with_merged: bool) -> list:
        """This run's rows (and, with ``with_merged``, the --merge files'), with their errors."""
        out = [dict(r) for r in runs]
        ran = {setting_key(r) for r in out[1:]}
        for path in args.merge if with_merged else ():  # rows of earlier runs (other meshes; other machines'
            with open(path) as fh:  # time is not mixed, and a setting this run ran again is this run's)
                out += [dict(r, family=r["family"] if r["family"] != "reference" else "newton")
                        for r in json.load(fh)["rows"] if r["device"] == device and r != out[0]
                        and setting_key(r) not in ran]
        out = [r for r in out if r["family"] != "preset" or matches_preset(r) == r["preset"]]  # drop stale presets
        for r in out:
            r["preset"] = matches_preset(r)
        errors(out)
        return out

    def write(complete: bool) -> list:
        """The results so far into --out (each finished setting is kept should a later one be
        interrupted); the plot and the merged rows once all have run."""
        out = table(with_merged=complete)
        with staged_output(args.out, "scenarios/accuracy_vs_time.py") as tmp:
            write_csv(tmp / "accuracy_vs_time.csv", out)
            write_json(tmp / "accuracy_vs_time.json", {"reference": out[0], "rows": out, "complete": complete,
                                                       "settings_planned": len(plan),
                                                       "environment": environment(device)})
            if complete:
                plot(out, tmp / "accuracy_vs_time.png", device)
        return out

    for k, setting in enumerate(plan):
        row = run_one(setting, device, args.du, progress=not args.quiet)
        runs.append(row)
        print(f"[{k + 1}/{len(plan)}] {row['family']:9s} {row['solver']:6s} {row['method']:7s} n_pad={row['n_pad']:4d} "
              f"tol={row['tol']:.0e} {row['dtype']}: ok={row['ok']} P_max={row['P_max_nN']} "
              f"u_C={row['u_jump_off_nm']} wall={row['wall_s']:.1f}s {row['message'][:120]}", flush=True)
        if not runs[0]["ok"]:
            break
        if k < len(plan) - 1:
            write(complete=False)
    if not runs[0]["ok"]:  # nothing to measure the errors against
        print("the reference run failed:", runs[0]["message"], file=sys.stderr)
        return 1
    rows = write(complete=True)
    ref = rows[0]
    print(f"\nreference: Newton, {ref['n_pad']} pad elements: P_max = {ref['P_max_nN']:.4f} nN, "
          f"u_jump_off = {ref['u_jump_off_nm']:.2f} nm ({device})")
    print(f"{'family':10s}{'setting':36s}{'err P_max':>11s}{'solver err':>11s}{'err u_C nm':>11s}{'wall s':>9s}")
    for r in rows[1:]:
        s = f"{r['solver']}/{r['method']} n={r['n_pad']} tol={r['tol']:.0e} {r['dtype']}"
        if r["ok"]:
            solver = f"{r['err_P_max_same_mesh_rel']:11.2e}" if r["err_P_max_same_mesh_rel"] is not None else f"{'':11s}"
            print(f"{r['family']:10s}{s:36s}{r['err_P_max_rel']:11.2e}{solver}{r['err_u_jump_off_nm']:11.3f}"
                  f"{r['wall_s']:9.1f}")
        else:
            print(f"{r['family']:10s}{s:36s}{'failed':>11s}{'':>22s}{r['wall_s']:9.1f}  {r['message'][:60]}")
    return 0


def setting_key(row) -> tuple:
    """What a row ran: its family, preset, solver, method, mesh, tolerance and precision."""
    return tuple(row.get(k) for k in ("family", "preset", "solver", "method", "n_pad", "n_shaft", "tol", "dtype", "du_nm"))


def matches_preset(row) -> str:
    """The name of the preset (warpgecko.gecko.presets) whose settings ``row`` ran, or ''."""
    from warpgecko.gecko.presets import SPATULA

    for name, p in SPATULA.items():
        if all(row.get(k) == v for k, v in p.items() if k not in ("n_shaft", "du")) and \
                row.get("du_nm") == p["du"] and row.get("n_shaft") == p["n_shaft"] and row.get("dtype") == "float64":
            return name
    return ""


def errors(rows):
    """Errors against the reference (rows[0]: the finest mesh), and the solver's own error: against
    Newton on the same mesh (None where no such run exists)."""
    ref = rows[0]
    newton = {r["n_pad"]: r for r in rows if r["solver"] == "newton" and r["ok"]}
    for r in rows:
        same = newton.get(r["n_pad"])
        r["err_P_max_rel"] = abs(r["P_max_nN"] - ref["P_max_nN"]) / ref["P_max_nN"] if r["ok"] else None
        r["err_u_jump_off_nm"] = abs(r["u_jump_off_nm"] - ref["u_jump_off_nm"]) if r["ok"] else None
        r["err_P_max_same_mesh_rel"] = (abs(r["P_max_nN"] - same["P_max_nN"]) / same["P_max_nN"]
                                        if r["ok"] and same is not None and r["solver"] != "newton" else None)


def plot(rows, path, device):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    style = {"mesh": ("o", "tab:blue"), "newton": ("s", "tab:green"), "tolerance": ("^", "tab:orange"),
             "variant": ("D", "tab:purple"), "float32": ("x", "tab:red"), "preset": ("*", "black")}
    fig, axes = plt.subplots(1, 2, figsize=(14, 5.5))
    for ax, key, what in ((axes[0], "err_P_max_rel", "against the finest Newton reference (mesh + solver)"),
                          (axes[1], "err_P_max_same_mesh_rel", "against Newton on the same mesh (solver only)")):
        for fam, (mk, col) in style.items():
            pts = [r for r in rows if r["family"] == fam and r["ok"] and r[key] is not None]
            if not pts:
                continue
            ax.scatter([r["wall_s"] for r in pts], [max(r[key], 1e-8) for r in pts], marker=mk, color=col,
                       label=fam, s=50)
            for r in pts:
                lab = {"mesh": f"{r['n_pad']}", "newton": f"N{r['n_pad']}", "tolerance": f"{r['tol']:.0e}",
                       "variant": r["method"], "float32": "f32", "preset": ""}[fam]
                lab = f"{lab} ({r['preset']})" if r.get("preset") else lab
                ax.annotate(lab, (r["wall_s"], max(r[key], 1e-8)), textcoords="offset points", xytext=(4, 4),
                            fontsize=7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"wall time of the pull-off to release (s, {device})")
        ax.set_ylabel("relative error in P_max")
        ax.set_title(what, fontsize=10)
        ax.grid(alpha=0.3, which="both")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        else:  # e.g. the presets alone: none has a Newton run on its own mesh to compare with
            ax.text(0.5, 0.5, "no run of this sweep has this comparison", transform=ax.transAxes, ha="center",
                    va="center", color="0.4")
    fig.suptitle("spatula pull-off: accuracy against time (labels: pad elements, tolerance, variant, preset)")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(cli.run(main))

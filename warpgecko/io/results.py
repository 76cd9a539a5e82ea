"""A run's results on disk: the JSON (the summary, the settings and the environment), the CSV (one
row per recorded state, with its ``kind``), the figure and, on request, the Rerun replay; and the
lines the scenarios print. Runs come from ``warpgecko.gecko.multiscale``.
"""
from __future__ import annotations

from pathlib import Path

from ..gecko import seta_pulloff, spatula_pulloff
from .outputs import environment, write_csv, write_json

SPATULA_FILES = ("spatula_pulloff.json", "spatula_pulloff.csv", "spatula_pulloff.png")
SETA_FILES = ("seta_pulloff.json", "seta_pulloff.csv", "seta_pulloff.png")
PATH_FILES = ("spatula_continuation.json", "spatula_continuation.csv", "spatula_continuation.png")


def write_spatula(run, folder, record=None) -> None:
    """``folder``/spatula_pulloff.{json,csv,png} of a ``SpatulaRun``, and its replay at ``record``."""
    from .plots import spatula_figure
    from .recording import record_spatula

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    s, p = run.summary, run.spatula.params
    write_json(folder / SPATULA_FILES[0], dict(s, environment=environment(s["device"])))
    write_csv(folder / SPATULA_FILES[1], spatula_pulloff.csv_rows(run.result))
    spatula_figure(run.result, run.spatula, folder / SPATULA_FILES[2],
                   title=f"spatula pull-off ({p.adhesion} adhesion, {p.n_pad} + {p.n_shaft} elements, "
                         f"{s['solver']}): P_max = {s['P_max_nN']:.2f} nN at u = {s['u_at_P_max_nm']:.1f} nm")
    if record is not None:
        record_spatula(record, run.result, run.spatula)
    if run.path is not None:
        write_spatula_path(run, folder)


def write_spatula_path(run, folder) -> None:
    """``folder``/spatula_continuation.{json,csv,png}: the S-shaped path of a ``SpatulaRun`` run
    with ``continuation`` (its summary, one CSV row per point, P(u) with the branches and folds)."""
    from ..gecko.spatula_continuation import PATH_COLUMN_UNITS
    from .plots import spatula_path_figure

    folder = Path(folder)
    s = run.summary
    write_json(folder / PATH_FILES[0], dict(s["continuation"], columns=PATH_COLUMN_UNITS, params=s["params"],
                                            du_nm=s["du_nm"], environment=environment(s["device"])))
    write_csv(folder / PATH_FILES[1], run.path.csv_rows())
    p = run.spatula.params
    spatula_path_figure(run.path, run.result, folder / PATH_FILES[2],
                        title=f"spatula equilibrium path by continuation ({p.adhesion} adhesion, {p.n_pad} + "
                              f"{p.n_shaft} elements): folds C at u = {run.path.fold_C['u_nm']:.3f} nm, "
                              f"D at u = {run.path.fold_D['u_nm']:.3f} nm")


def write_seta(run, folder, record=None) -> None:
    """``folder``/seta_pulloff.{json,csv,png} of a ``SetaRun``, and its replay at ``record``."""
    from .plots import seta_figure
    from .recording import record_seta

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    s = run.summary
    write_json(folder / SETA_FILES[0], dict(s, environment=environment(s["device"])))
    write_csv(folder / SETA_FILES[1], seta_pulloff.csv_rows(run.result))
    seta_figure(run.result, run.seta, run.picks(), folder / SETA_FILES[2], paper=s["paper"],
                title=f"{'soft' if s['soft'] else 'stiff'} seta pull-off: P_max = {s['P_max_uN']:.3f} µN at "
                      f"u = {s['u_at_P_max_um']:.2f} µm ({s['n_attached_at_P_max']} of {s['n_tips']} tips attached)")
    if record is not None:
        record_seta(record, run.result, run.seta)


def spatula_report(s: dict) -> list[str]:
    """The lines the spatula scenario prints: the paper's numbers beside ours."""
    from ..gecko import paper

    p = s["params"]
    lines = [f"spatula pull-off ({s['device']}, {s['solver']}, {p['adhesion']}, {p['n_pad']}+{p['n_shaft']} elements):"]
    for k in ("P_max_nN", "u_at_P_max_nm", "u_jump_off_nm", "u_release_nm", "H_sp_nm", "pad_area_um2",
              "rigid_pulloff_uN"):
        ref = paper.SPATULA.get(k)
        lines.append(f"  {k:18s} {s[k]:10.4g}" + (f"   (paper {ref})" if ref else ""))
    lines.append(f"  wall time          {s['wall_s']:10.1f} s")
    c = s.get("continuation")
    if c:
        lines.append(f"  continuation: fold C at u = {c['u_C_nm']:.4f} nm (protocol {c['protocol_u_C_nm']:.4f}), "
                     f"fold D at u = {c['u_D_nm']:.4f} nm (protocol {c['protocol_u_D_nm']:.4f}); hysteresis "
                     f"{c['hysteresis_aJ']:.2f} aJ per cycle; {c['n_points']} points in {c['wall_s']:.1f} s")
    return lines


def seta_report(s: dict) -> list[str]:
    """The lines the seta scenario prints: the paper's numbers beside ours."""
    lines = [f"{'soft' if s['soft'] else 'stiff'} seta pull-off ({s['device']}, {s['solver']}):"]
    for k in ("P_max_uN", "u_at_P_max_um", "n_attached_at_P_max", "n_tips_pushed_at_P_max", "upper_bound_uN",
              "L_se_um", "L_sh_um"):
        ref = s["paper"].get(k)
        lines.append(f"  {k:22s} {s[k]:10.4g}" + (f"   (paper {ref})" if ref else ""))
    if s.get("stability_checked"):
        lines.append(f"  unstable equilibria    {s['n_unstable_equilibria']:10d}   of {s['n_rows']} "
                     f"(singular: {s['n_singular_equilibria']})")
    lines.append(f"  wall time              {s['wall_s']:10.1f} s")
    return lines

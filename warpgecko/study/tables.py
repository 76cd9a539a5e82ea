"""A study's results: the tidy table (one row per variant), the tip laws of its spatulae and the
summary, with what a random study implies for the seta.

Table columns: ``variant``, ``chunk``, the varied parameters (SpatulaParams units: nm, GPa, aJ,
degrees), ``status`` ('ok' / 'failed'), ``reason``, then the spatula's results (``RESULTS``: nN,
nm, um^2, uN as their names say) and the states A-E (``u_<X>_nm``, ``P_<X>_nN``); a failed variant
keeps its row with the results empty. Written as CSV, and as Parquet too (pyarrow) from
``PARQUET_ROWS`` rows on.
"""
from __future__ import annotations

import importlib.util

import numpy as np

from ..io.outputs import write_csv
from .spec import StudySpec

RESULTS = ("P_max_nN", "u_at_P_max_nm", "u_jump_off_nm", "u_release_nm", "u_free_nm", "u_jump_to_contact_nm",
           "H_sp_nm", "pad_area_um2", "rigid_pulloff_uN", "n_rows", "iterations_total")
STATES = "ABCDE"
#: tables of at least this many rows are also written as Parquet (when pyarrow is installed)
PARQUET_ROWS = 1000
#: the tips of the paper's seta
N_TIPS = 256
#: resamples of the bootstrap of a 256-tip seta's upper bound
BOOTSTRAP = 4000


def _value(x):
    return None if x is None else (x.item() if isinstance(x, np.generic) else x)


def table(spec: StudySpec, chunks: dict[int, dict]) -> list[dict]:
    """One row per variant, in variant order, from the finished ``chunks`` (all of them)."""
    rows = []
    for k in range(spec.n_chunks):
        for i, res in zip(spec.chunk(k), chunks[k]["results"]):
            row = {"variant": i, "chunk": k, **spec.variants[i], "status": res["status"], "reason": res["reason"]}
            row.update({key: _value(res.get(key)) for key in RESULTS})
            states = res.get("states") or {}
            for s in STATES:
                row[f"u_{s}_nm"] = _value(states.get(s, {}).get("u_nm"))
                row[f"P_{s}_nN"] = _value(states.get(s, {}).get("P_nN"))
            rows.append(row)
    return rows


def tip_laws(spec: StudySpec, chunks: dict[int, dict]) -> list[dict]:
    """The fitted tip law (``TipLaw.to_dict``) and H_sp (nm) of every variant that finished ok."""
    return [{"variant": i, "H_sp_nm": _value(res["H_sp_nm"]), "tip_law": res["tip_law"]}
            for k in range(spec.n_chunks) for i, res in zip(spec.chunk(k), chunks[k]["results"])
            if res["status"] == "ok" and "tip_law" in res]


def write_table(rows: list[dict], base) -> list[str]:
    """``base``.csv, and ``base``.parquet where the table is large and pyarrow is there; the names."""
    write_csv(f"{base}.csv", rows)
    names = [f"{base.name}.csv"]
    if len(rows) >= PARQUET_ROWS and importlib.util.find_spec("pyarrow") is not None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        pq.write_table(pa.Table.from_pylist(rows), f"{base}.parquet")
        names.append(f"{base.name}.parquet")
    return names


def _quantiles(x) -> dict:
    q = np.quantile(x, [0.05, 0.5, 0.95])
    return {"mean": float(np.mean(x)), "std": float(np.std(x, ddof=1)) if len(x) > 1 else 0.0,
            "min": float(np.min(x)), "q05": float(q[0]), "median": float(q[1]), "q95": float(q[2]),
            "max": float(np.max(x))}


def _correlation(x, y) -> float | None:
    """Pearson's correlation of x and y; None where either is constant."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return float(np.corrcoef(x, y)[0, 1]) if np.ptp(x) > 0 and np.ptp(y) > 0 else None


def seta_bound(P_max_nN, seed: int = 0) -> dict:
    """What the spatulae's P_max (nN) imply for a seta of ``N_TIPS`` tips (uN): the upper bound
    ``N_TIPS`` x P_max if every tip had the same spatula (its quantiles over the spatulae), and the
    bound of a seta whose tips each carry their own spatula, drawn independently from the sample
    (the sum of ``N_TIPS`` draws with replacement; ``BOOTSTRAP`` resamples)."""
    P = np.asarray(P_max_nN, float)
    draws = np.random.default_rng(seed).choice(P, size=(BOOTSTRAP, N_TIPS)).sum(axis=1) * 1e-3
    return {"same_spatula_uN": _quantiles(N_TIPS * P * 1e-3), "own_spatulae_uN": _quantiles(draws),
            "own_spatulae_draws_uN": draws}


def summary(spec: StudySpec, rows: list[dict]) -> dict:
    """The study in numbers: counts, the failed variants with their reasons, the range of each
    result, and per varied parameter the mean result at each of its values (grid) or the
    correlation with P_max (random); for a random study the P_max distribution and the seta's."""
    ok = [r for r in rows if r["status"] == "ok"]
    out = {"kind": spec.kind, "varied": spec.varied, "n_variants": len(rows), "n_ok": len(ok),
           "n_failed": len(rows) - len(ok),
           "failed": [{"variant": r["variant"], **{p: r[p] for p in spec.varied}, "reason": r["reason"]}
                      for r in rows if r["status"] != "ok"],
           "results": {k: _quantiles([r[k] for r in ok]) for k in ("P_max_nN", "u_release_nm", "u_jump_off_nm",
                                                                     "H_sp_nm") if ok}}
    trends = {}
    for p in spec.varied:
        if spec.kind == "grid":
            values = sorted({r[p] for r in ok})
            trends[p] = {k: [float(np.mean([r[k] for r in ok if r[p] == v])) for v in values]
                         for k in ("P_max_nN", "u_release_nm", "H_sp_nm")}
            trends[p]["values"] = values
        elif len(ok) > 2:
            trends[p] = {f"corr_with_{k}": _correlation([r[p] for r in ok], [r[k] for r in ok])
                         for k in ("P_max_nN", "u_release_nm", "H_sp_nm")}
    out["trends"] = trends
    if spec.kind == "random" and ok:
        bound = seta_bound([r["P_max_nN"] for r in ok], seed=spec.random["seed"])
        bound.pop("own_spatulae_draws_uN")
        out["seta"] = {"n_tips": N_TIPS, "upper_bound": bound,
                       "jump_off_spread_nm": _quantiles([r["u_jump_off_nm"] for r in ok]),
                       "meaning": f"upper bound of the seta's pull-off force: {N_TIPS} x P_max when every tip "
                                  f"carries the same spatula, or the sum of {N_TIPS} independent draws when each tip "
                                  "carries its own (uN); the spread of the jump-off u_C is how far apart the tips "
                                  "of such a seta let go (nm); scenarios/seta_pulloff.py --tip-variability runs it"}
    return out

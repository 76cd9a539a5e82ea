#!/usr/bin/env python
"""Compare two runs of one scenario (e.g. the same spatula or seta pull-off on the CPU and on a GPU).

Reads DIR_A/NAME.json and .csv and DIR_B/NAME.json and .csv (NAME: the scenario's result name,
``spatula_pulloff`` or ``seta_pulloff``) and reports, for every numeric top-level result that both
JSON files hold (timings, iteration counts and settings left out), the relative difference
|a - b| / max(|a|, |b|); for the CSV, whether both have the same rows and branches, and the largest
difference of each numeric column that both hold relative to that column's largest magnitude
(columns only one run holds are named, not compared). Writes OUT (JSON)
and prints it; exit 1 if any relative difference exceeds --rtol.

    python scenarios/compare_runs.py out/cpu out/gpu --name spatula_pulloff --out out/cpu_vs_gpu.json
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

from warpgecko.io.cli import positive

SKIP = ("wall_s", "iterations_total", "du_nm", "relaxation_tol", "newton_first", "implicit_steps", "presmooth", "n_rows")


def parser():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", help="first result folder")
    ap.add_argument("b", help="second result folder")
    ap.add_argument("--name", required=True, choices=["spatula_pulloff", "seta_pulloff"])
    ap.add_argument("--out", required=True, help="JSON file to write")
    ap.add_argument("--rtol", type=positive(float, "--rtol"), default=1e-9)
    return ap


def _rel(a: float, b: float) -> float:
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0.0 else abs(a - b) / scale


def _numeric(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def compare(a: Path, b: Path, name: str) -> dict:
    ja, jb = (json.loads((d / f"{name}.json").read_text()) for d in (a, b))
    scalars = {k: _rel(ja[k], jb[k]) for k in sorted(ja) if k in jb and k not in SKIP
               and _numeric(ja[k]) and _numeric(jb[k])}
    ra, rb = (list(csv.DictReader((d / f"{name}.csv").open())) for d in (a, b))
    out = {"a": str(a), "b": str(b), "scalars_rel": scalars, "rows": [len(ra), len(rb)],
           "devices": [ja.get("device"), jb.get("device")], "wall_s": [ja.get("wall_s"), jb.get("wall_s")]}
    if len(ra) != len(rb):
        out["csv"] = "different number of rows"
        return out
    shared = [c for c in ra[0] if c in rb[0]]
    only = sorted(set(ra[0]) ^ set(rb[0]))
    if only:
        out["csv_columns_in_one_run_only"] = only  # e.g. the seta's negative_eigenvalues (--check-stability)
    text_cols = [c for c in shared if not _is_float(ra[0][c])]
    out["same_branches"] = all(x[c] == y[c] for x, y in zip(ra, rb) for c in text_cols if c != "solver")
    cols = {}
    for c in shared:
        if c in text_cols or c in ("iterations", "residual"):
            continue
        va, vb = [float(r[c]) for r in ra], [float(r[c]) for r in rb]
        scale = max(max(abs(v) for v in va), max(abs(v) for v in vb)) or 1.0
        cols[c] = max(abs(x - y) for x, y in zip(va, vb)) / scale
    out["csv_columns_rel"] = cols
    return out


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def worst(result: dict) -> float:
    values = list(result["scalars_rel"].values()) + list(result.get("csv_columns_rel", {}).values())
    if "csv" in result or not result.get("same_branches", False):
        return math.inf
    return max(values, default=0.0)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    a, b = Path(args.a), Path(args.b)
    for d in (a, b):
        for ext in ("json", "csv"):
            if not (d / f"{args.name}.{ext}").is_file():
                print(f"error: {d / f'{args.name}.{ext}'} does not exist", file=sys.stderr)
                return 2
    result = compare(a, b, args.name)
    result["worst_rel"] = worst(result)
    result["rtol"] = args.rtol
    result["agree"] = result["worst_rel"] <= args.rtol
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1))
    print(json.dumps(result, indent=1))
    return 0 if result["agree"] else 1


if __name__ == "__main__":
    sys.exit(main())

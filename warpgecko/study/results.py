"""A finished study on disk: the table (``study.csv``, ``study.parquet`` when large), the tip laws
of its spatulae (``tip_laws.json``, read by ``scenarios/seta_pulloff.py --tip-variability``), the
summary (``study_summary.json``) and the figures, from its chunk files."""
from __future__ import annotations

from pathlib import Path

from ..io.outputs import environment, write_json
from . import store, tables
from .plots import study_figures

TABLE = "study"
LAWS = "tip_laws.json"
SUMMARY = "study_summary.json"


def write_results(spec, out, run: dict, device: str) -> dict:
    """Write the results of the complete study in ``out`` (every chunk finished); ``run``: what
    ``runner.run_study`` returned. Returns the summary."""
    out = Path(out)
    chunks = store.finished(out, spec)
    missing = sorted(set(range(spec.n_chunks)) - set(chunks))
    if missing:
        raise RuntimeError(f"chunk(s) {missing} of {out} are not finished; rerun the study to compute them")
    rows = tables.table(spec, chunks)
    files = tables.write_table(rows, out / TABLE)
    laws = tables.tip_laws(spec, chunks)
    write_json(out / LAWS, {"study": str(out), "kind": spec.kind, "varied": spec.varied, "laws": laws,
                            "meaning": "the fitted tip law (TipLaw.to_dict) and H_sp (nm) of every variant that "
                                       "finished ok, by variant index of study.csv"})
    files.append(LAWS)
    files += study_figures(spec, rows, laws, out)
    summary = tables.summary(spec, rows)
    summary.update({"spec": {k: v for k, v in spec.to_dict().items() if k != "variants"},
                    "n_chunks": spec.n_chunks, "chunks_computed_now": run["computed"],
                    "chunks_reused": run["reused"], "wall_s_now": run["wall_s"],
                    "chunk_wall_s_total": sum(c["wall_s"] for c in chunks.values()),
                    "workers": sorted({f"{c['host']}:{c['pid']} ({c['device']})" for c in chunks.values()}),
                    "table": files[0], "environment": environment(device)})
    write_json(out / SUMMARY, summary)
    files.append(SUMMARY)
    store.mark_done(out, files + [store.SPEC_FILE, store.CHUNKS])
    return summary

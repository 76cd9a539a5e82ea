"""The seta scenario end to end on a coarse seta (1 element per branch, 500 nm steps), in-process,
with the tip law of the paper's spatula mesh: the results folder, JSON and CSV that define P_max
alike and say which rows are equilibria, every recorded equilibrium stable, and a replay whose
curve is P against u with its saved layout."""
import csv
import importlib.util
import json
import shutil

import numpy as np
import pytest

from test_scenario_flags import LAW, script


@pytest.fixture(scope="module")
def seta_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("multiscale")
    (base / "spatula").mkdir()
    shutil.copy(LAW, base / "spatula" / "spatula_pulloff.json")
    out = base / "seta"
    argv = ["--out", str(out), "--spatula", str(base / "spatula"), "--n-per-branch", "1", "--du", "500",
            "--device", "cpu", "--quiet", "--check-stability"]
    if importlib.util.find_spec("rerun") is not None:
        argv += ["--record", str(out / "seta.rrd")]
    assert script("seta_pulloff.py").main(argv) == 0
    return out


def test_results_folder_is_complete(seta_run):
    names = {p.name for p in seta_run.iterdir()}
    assert {"seta_pulloff.json", "seta_pulloff.csv", "seta_pulloff.png", ".warpgecko-results.json"} <= names
    assert not list(seta_run.parent.glob(".*staging-*"))


def test_json_and_csv_define_P_max_alike_and_mark_cascade_states(seta_run):
    s = json.loads((seta_run / "seta_pulloff.json").read_text())
    rows = list(csv.DictReader(open(seta_run / "seta_pulloff.csv")))
    kinds = {r["kind"] for r in rows}
    assert kinds == {"equilibrium", "cascade"}  # a coarse step releases in cascades
    eq = [r for r in rows if r["kind"] == "equilibrium"]
    assert s["n_equilibria"] == len(eq) and s["n_cascade_states"] == len(rows) - len(eq) and s["n_rows"] == len(rows)
    assert max(float(r["P_uN"]) for r in eq) == pytest.approx(s["P_max_uN"], rel=1e-12)
    assert "equilibrium" in s["P_max_definition"] and set(s["csv_kind"]) == kinds
    assert s["spatula_H_sp_nm"] == json.loads(LAW.read_text())["H_sp_nm"]
    assert s["solver"] == "newton" and s["newton_tangent"] == "exact" and s["u_max_nm"] == 10000.0


def test_every_recorded_equilibrium_is_stable(seta_run):
    """``--check-stability``: the negative eigenvalues of every row's tangent, in the CSV, and the
    JSON's counts of saddles and singular tangents; the route's equilibria are all stable."""
    s = json.loads((seta_run / "seta_pulloff.json").read_text())
    rows = list(csv.DictReader(open(seta_run / "seta_pulloff.csv")))
    counts = [int(r["negative_eigenvalues"]) for r in rows]
    assert s["stability_checked"] is True
    assert s["n_unstable_equilibria"] == sum(c > 0 for c in counts) and s["n_singular_equilibria"] == counts.count(-1)
    assert counts == [0] * len(rows)


def test_replay_plots_P_against_u_in_its_saved_layout(seta_run):
    pytest.importorskip("rerun")
    from warpgecko.io.recording import read_recording, read_series

    info = read_recording(seta_run / "seta.rrd")
    assert info["timelines"] == ["load_step", "u_nm"]
    assert info["blueprint"]["timeline"] == "u_nm"
    assert sorted(v[0] for v in info["blueprint"]["views"]) == ["3D", "TimeSeries", "TimeSeries"]
    rows = list(csv.DictReader(open(seta_run / "seta_pulloff.csv")))
    eq = [r for r in rows if r["kind"] == "equilibrium"]
    u, P = read_series(seta_run / "seta.rrd", "curve/P_uN/equilibrium", "u_nm")
    assert u.tolist() == [round(float(r["u_um"]) * 1000) for r in eq]
    assert np.allclose(P, [float(r["P_uN"]) for r in eq])  # in uN
    n_u, n = read_series(seta_run / "seta.rrd", "tips/attached", "u_nm")
    assert n[0] == 256 and n[-1] == 0 and len(n) == len(rows)

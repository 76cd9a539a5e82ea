"""Parameter studies (issue 11 items 4-5): the variants a study's flags describe, the chunk files
and their resumption, the table (failed copies kept with their reason), and a Dask LocalCluster
whose table equals the local one row for row.

The study machinery runs here with ``study_double.run_batch`` (the signature and keys of
``spatula_batch.run_batch``, numbers a deterministic function of the parameters) so that these
tests take seconds; the physics of a batch is tested with the real run_batch (test_batch.py), and
docs/benchmarks.md compares a real 32-variant study on Dask with the local one."""
import csv
import json
import sys

import numpy as np
import pytest

import study_double
from test_scenario_flags import script
from warpgecko.study import spec as sspec

DOUBLE = "study_double:run_batch"


def study(out, *flags):
    return script("spatula_study.py").main(["--out", str(out), "--device", "cpu", "--quiet", "--batch-fn", DOUBLE,
                                            *flags])


def table(out):
    return list(csv.DictReader(open(out / "study.csv")))


def test_grid_takes_start_stop_count_and_lists_and_runs_every_combination():
    st = sspec.grid_study([("alpha_sp", "30:90:13"), ("E", "1,2,4")], {}, "fast", {"n_pad": 20}, 5)
    assert st.varied == ["alpha_sp_deg", "E"] and len(st.variants) == 39 and st.n_chunks == 8
    alphas = sorted({v["alpha_sp_deg"] for v in st.variants})
    assert np.allclose(alphas, np.arange(30.0, 90.1, 5.0))
    assert [v["E"] for v in st.variants[:4]] == [1.0, 2.0, 4.0, 1.0]  # the last parameter varies fastest
    assert st.params(38).n_pad == 20 and st.params(38).alpha_sp_deg == 90.0
    with pytest.raises(ValueError, match="alpha_sp_deg"):
        sspec.grid_study([("alpha_sp", "30:95:3")], {}, "fast", {}, 4)  # 95 degrees is out of (0, 90]


def test_random_draws_are_lognormal_with_the_mean_and_cv_asked_for():
    draws = sspec.random_variants(20000, 7, [("E", 0.2), ("A_H", 0.05)], {"E": 3.0, "A_H": 0.1})
    E = np.array([v["E"] for v in draws])
    A = np.array([v["A_H"] for v in draws])
    assert abs(E.mean() / 3.0 - 1) < 0.01 and abs(E.std() / E.mean() - 0.2) < 0.01
    assert abs(A.mean() / 0.1 - 1) < 0.005 and abs(A.std() / A.mean() - 0.05) < 0.005
    logE = np.log(E)
    assert abs(np.mean((logE - logE.mean()) ** 3) / logE.std() ** 3) < 0.05  # log E is symmetric: lognormal
    assert abs(np.corrcoef(E, A)[0, 1]) < 0.03  # independent draws
    st = sspec.random_study(50, 7, [("E", 0.2)], {"E": 3.0}, "fast", {}, 8)  # --param E=3 is the mean
    assert [v["E"] for v in st.variants] == [v["E"] for v in sspec.random_variants(50, 7, [("E", 0.2)], {"E": 3.0})]
    assert st.random["mean"] == {"E": 3.0} and st.n_chunks == 7


def test_failed_copies_stay_in_the_table_with_their_reason(tmp_path):
    out = tmp_path / "grid"
    assert study(out, "--vary", "alpha_sp=30:90:3", "--vary", "E=0.001,2", "--batch", "4") == 0
    rows = table(out)
    assert [int(r["variant"]) for r in rows] == list(range(6))
    failed = [r for r in rows if r["status"] == "failed"]
    assert [float(r["E"]) for r in failed] == [0.001] * 3 and all("E = 0.001" in r["reason"] for r in failed)
    assert all(r["P_max_nN"] == "" for r in failed) and all(float(r["P_max_nN"]) > 0 for r in rows if r not in failed)
    s = json.loads((out / "study_summary.json").read_text())
    assert s["n_failed"] == 3 and len(s["failed"]) == 3 and s["n_ok"] == 3
    assert {"study_vs_alpha_sp_deg.png", "study_vs_E.png", "tip_laws.json", ".warpgecko-results.json"} <= \
        {p.name for p in out.iterdir()}
    assert len(json.loads((out / "tip_laws.json").read_text())["laws"]) == 3


def test_a_rerun_computes_only_the_missing_chunks(tmp_path, monkeypatch, capsys):
    out = tmp_path / "resume"
    flags = ["--random", "10", "--seed", "2", "--cv", "A_H=0.1,L_sp=0.05", "--batch", "3"]
    # interrupted in chunk 2 (a copy of that chunk raises KeyboardInterrupt): chunks 0-1 are kept
    target = sspec.random_study(10, 2, [("A_H", 0.1), ("L_sp", 0.05)], {}, "fast", {}, 3).variants[7]["A_H"]
    monkeypatch.setattr(study_double, "INTERRUPT_AT_A_H", target)
    assert study(out, *flags) == 130
    assert "2 of 4 chunks finished and kept" in capsys.readouterr().err
    assert sorted(p.name for p in (out / "chunks").iterdir()) == ["chunk_0000.json", "chunk_0001.json"]
    assert not (out / "study.csv").exists()
    monkeypatch.setattr(study_double, "INTERRUPT_AT_A_H", None)
    study_double.CALLS.clear()
    assert study(out, *flags) == 0
    assert len(study_double.CALLS) == 4  # chunks 2 (3 variants) and 3 (1 variant) only
    first = (out / "study.csv").read_text()
    # a deleted chunk and a truncated one are computed again, the others reused: the same table
    (out / "chunks" / "chunk_0001.json").unlink()
    text = (out / "chunks" / "chunk_0003.json").read_text()
    (out / "chunks" / "chunk_0003.json").write_text(text[: len(text) // 2])
    study_double.CALLS.clear()
    assert study(out, *flags) == 0
    assert len(study_double.CALLS) == 4
    assert (out / "study.csv").read_text() == first
    s = json.loads((out / "study_summary.json").read_text())
    assert s["chunks_computed_now"] == [1, 3] and s["chunks_reused"] == [0, 2]


def test_another_study_into_the_same_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "s"
    assert study(out, "--vary", "E=1,2") == 0
    with pytest.raises(SystemExit) as exit_:
        study(out, "--vary", "E=1,3")
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "holds another study" in err and "variants" in err
    assert [float(r["E"]) for r in table(out)] == [1.0, 2.0]


def test_random_study_reports_the_seta_bound_and_feeds_the_seta_tips(tmp_path):
    out = tmp_path / "random"
    assert study(out, "--random", "12", "--cv", "A_H=0.1", "--batch", "5") == 0
    s = json.loads((out / "study_summary.json").read_text())
    P = np.array([float(r["P_max_nN"]) for r in table(out)])
    same = s["seta"]["upper_bound"]["same_spatula_uN"]
    assert same["mean"] == pytest.approx(256 * P.mean() * 1e-3)
    own = s["seta"]["upper_bound"]["own_spatulae_uN"]
    assert own["mean"] == pytest.approx(256 * P.mean() * 1e-3, rel=0.01)  # the sum of 256 draws
    assert own["std"] < 0.2 * same["std"]  # independent tips average out: about same / sqrt(256)
    assert (out / "study_distribution.png").stat().st_size > 20_000
    from warpgecko.gecko.tip_law import draw_tip_laws

    entries = json.loads((out / "tip_laws.json").read_text())["laws"]
    tips = draw_tip_laws(entries, 256, seed=1)
    P_tip = np.array([law.P_max_nN for law in tips["laws"]])[tips["law_of_tip"]]
    assert len(tips["laws"]) == 12 and len(set(tips["variant_of_tip"])) == 12  # each of the 12 drawn
    assert P_tip.std() > 0 and tips["law_of_tip"].shape == (256,)


def test_dask_local_cluster_gives_the_local_table_row_for_row(tmp_path, monkeypatch):
    """A distributed.LocalCluster of 2 worker processes on the CPU, reached as --scheduler
    dask://HOST:PORT (--dask-local N starts the same cluster inside the run)."""
    distributed = pytest.importorskip("distributed")
    import os
    from pathlib import Path

    # the workers import the double from tests/ (and warpgecko from this checkout, conftest.py)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")]))
    flags = ["--vary", "alpha_sp=40:80:3", "--vary", "A_H=0.09,0.11", "--vary", "E=0.001,2", "--batch", "2"]
    assert study(tmp_path / "local", *flags) == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cl:
        address = cl.scheduler_address.replace("tcp://", "dask://")
        assert study(tmp_path / "dask", *flags, "--scheduler", address) == 0
    assert (tmp_path / "dask" / "study.csv").read_text() == (tmp_path / "local" / "study.csv").read_text()
    s = json.loads((tmp_path / "dask" / "study_summary.json").read_text())
    assert len(s["workers"]) == 2 and s["n_failed"] == 6  # both workers ran chunks; failed rows came back too
    assert not any(str(os.getpid()) in w for w in s["workers"])  # none ran in this process


def test_a_dask_flag_without_dask_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    for flag in (["--dask-local", "2"], ["--scheduler", "dask://localhost:8786"]):
        with pytest.raises(SystemExit) as exit_:
            study(tmp_path / "s", "--vary", "E=1,2", *flag)
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and flag[0] in err and "pip install 'warpgecko[dask]'" in err
    assert not (tmp_path / "s").exists()


def test_each_seta_tip_carries_its_own_law():
    """--tip-variability's seta: tips alternate between the stored law and one with P x 1.5; the
    kernel's tip forces follow each tip's law, and the upper bound sums the tips' P_max."""
    from warpgecko.gecko.seta import SetaParams
    from warpgecko.gecko.seta_pulloff import build_seta_scene
    from warpgecko.gecko.tip_law import TipLaw
    from warpgecko.scene import Scene

    law = TipLaw.load(study_double.Path(study_double.__file__).parent / "data" / "spatula_pulloff_paper.json")
    strong = TipLaw.from_dict(dict(law.to_dict(), coef={k: [1.5 * c for c in v] for k, v in law.coef.items()},
                                   P_max_nN=1.5 * law.P_max_nN))
    which = np.arange(256) % 2
    ss = build_seta_scene(SetaParams(n_per_branch=1), [law, strong], device="cpu", law_of_tip=which)
    st, ctl = ss.scene.state(), ss.model.control()
    x = st.positions()
    x[ss.tips.nodes, 2] += 60.0  # every tip pulled 60 nm off its state B
    st.x.assign(x)
    tips_only = Scene(ss.model, [ss.tips], [ss.clamp], force_scale=1.0, length_scale=1.0)
    f_z = tips_only.evaluate_forces(st, ctl)[0].numpy()[ss.tips.nodes, 2]  # the kernel's force on each tip, nN
    P60 = law.attached(60.0)[0]
    assert P60 > 1.0
    assert np.allclose(-f_z[which == 0], P60) and np.allclose(-f_z[which == 1], 1.5 * P60)  # P > 0 pulls down
    assert np.allclose(ss.tips.tip_forces(st), -f_z)


def test_a_large_table_is_also_written_as_parquet(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    from warpgecko.study.tables import PARQUET_ROWS, write_table

    rows = [{"variant": i, "E": 1.0 + i, "status": "ok" if i % 7 else "failed", "P_max_nN": None if i % 7 == 0
             else 8.0 + 1e-3 * i} for i in range(PARQUET_ROWS)]
    assert write_table(rows[:10], tmp_path / "small") == ["small.csv"]
    assert write_table(rows, tmp_path / "big") == ["big.csv", "big.parquet"]
    back = pq.read_table(tmp_path / "big.parquet").to_pylist()
    assert back == rows  # failed rows keep their empty results (null)


@pytest.mark.parametrize("overrides, match", [({"n_pad": 0}, "n_pad"), ({"glue": 1}, "unknown spatula setting"),
                                              ({"du": -1.0}, "du"), ({"solver": "euler"}, "solver"),
                                              ({"newton_first": -1}, "newton_first")])
def test_run_batch_refuses_bad_settings_before_any_work(overrides, match):
    from warpgecko.gecko.presets import spatula_settings
    from warpgecko.gecko.spatula import SpatulaParams
    from warpgecko.gecko.spatula_batch import run_batch

    with pytest.raises(ValueError, match=match):
        run_batch([SpatulaParams()], "fast", device="cpu", progress=False, **overrides)
    assert spatula_settings("fast", n_pad=40, du=5)["n_pad"] == 40  # good overrides replace the preset's

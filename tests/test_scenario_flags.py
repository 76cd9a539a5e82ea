"""The scenarios' command lines (issues 5 and 10): every bad flag is rejected before any work, with a
message naming it, rc 2, and nothing written; every flag has help with its default; the checks run
without Warp (so they answer in the first second); Ctrl-C and SIGTERM end a run with one line.

The bad flags run in-process (``main(argv)`` of each script); one subprocess case per script shows
the same from the shell, with a ``warp`` that cannot be imported."""
import importlib.util
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
SCRIPTS = ("spatula_pulloff.py", "seta_pulloff.py", "bench_relaxation.py", "accuracy_vs_time.py",
           "cantilever_demo.py", "pyelastica_reference.py", "convergence_study.py", "bench_spatula_batch.py",
           "spatula_study.py")
LAW = ROOT / "tests" / "data" / "spatula_pulloff_paper.json"


def script(name):
    """The scenario module ``name`` (imported once, as the shell would run it)."""
    key = f"scenario_{name[:-3]}"
    if key not in sys.modules:
        spec = importlib.util.spec_from_file_location(key, SCENARIOS / name)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[key] = mod
        spec.loader.exec_module(mod)
    return sys.modules[key]


@pytest.fixture
def spatula_dir(tmp_path):
    """A folder holding a spatula result (the paper-mesh law of tests/data)."""
    d = tmp_path / "spatula"
    d.mkdir()
    shutil.copy(LAW, d / "spatula_pulloff.json")
    return d


BAD = {
    "spatula_pulloff.py": [["--n-pad", "0"], ["--n-shaft", "-3"], ["--du", "-2"], ["--tol", "nan"],
                           ["--adhesion", "glue"], ["--solver", "euler"], ["--method", "leapfrog"],
                           ["--accuracy", "perfect"], ["--tangent", "secant"], ["--quadrature", "simpson"],
                           ["--device", "tpu"], ["--record", "x.txt"], ["--newton-first", "-1"],
                           ["--param", "n_pad"], ["--param", "stiffness=3"], ["--param", "E=-2"], ["--param", "n_pad=50"]],
    "seta_pulloff.py": [["--du", "0"], ["--u-max", "-1"], ["--n-per-branch", "0"], ["--tol", "inf"],
                        ["--spatula-n-pad", "2.5"], ["--solver", "euler"], ["--device", "cuda:x"],
                        ["--spatula", "/nonexistent/spatula"], ["--record", "x.txt"], ["--newton-first", "2.5"],
                        ["--spatula-param", "glue=1"], ["--spatula-param", "n_shaft=3"], ["--spatula-accuracy", "perfect"],
                        ["--tip-variability", "/nonexistent/study"], ["--tip-seed", "-1"],
                        ["--tip-variability", str(LAW.parent), "--spatula-param", "E=3"]],
    "bench_relaxation.py": [["--nodes", "336,0"], ["--batch", "0"], ["--methods", "kinetic,leapfrog"],
                            ["--tol", "-1e-8"], ["--max-solve-s", "0"], ["--device", "gpu"]],
    "accuracy_vs_time.py": [["--meshes", "75,-1"], ["--tols", "1e-3,0"], ["--tol-mesh", "0"], ["--du", "0"],
                            ["--methods", "newton"], ["--presets", "slow"], ["--families", "all"],
                            ["--reference-mesh", "-5"], ["--device", "tpu"], ["--reference-from", "/nonexistent.json"]],
    "cantilever_demo.py": [["--elements", "0"], ["--load", "-5"], ["--device", "tpu"]],
    "convergence_study.py": [["--cases", "slender,glass"], ["--device", "tpu"]],
    "spatula_study.py": [["--batch", "0"], ["--vary", "alpha_sp=30:95:3"], ["--vary", "stiffness=1,2"],
                         ["--vary", "E=1:2"], ["--random", "0"], ["--random", "4"], ["--cv", "E=0.1"],
                         ["--random", "4", "--cv", "E=-0.1"], ["--dask-local", "0"], ["--scheduler", "http://h:1"],
                         ["--param", "E=-2", "--vary", "alpha_sp=30,60"], ["--accuracy", "perfect"],
                         ["--device", "tpu"], ["--batch-fn", "nowhere:run", "--vary", "E=1,2"],
                         ["--n-pad", "0"], ["--du", "-1"]],
    "pyelastica_reference.py": [["--elements", "0"], ["--load", "-1"], ["--tol", "0"], ["--max-wall-s", "nan"]],
    "bench_spatula_batch.py": [["--sizes", "1,0"], ["--accuracy", "perfect"], ["--n-pad", "0"], ["--du", "-1"],
                               ["--cv", "-0.1"], ["--singles", "-1"], ["--device", "tpu"], ["--solver", "fire"]],
}
CASES = [(s, flag) for s, flags in BAD.items() for flag in flags]


def rejected(name, argv, capsys) -> str:
    """Run ``main(argv)`` of ``name``; assert rc 2 and return the message."""
    with pytest.raises(SystemExit) as exit_:
        script(name).main(argv)
    assert exit_.value.code == 2
    return capsys.readouterr().err


@pytest.mark.parametrize("name, flag", CASES, ids=[f"{s}{' '.join(f)}" for s, f in CASES])
def test_bad_flag_is_named_and_nothing_is_written(name, flag, tmp_path, capsys):
    out = tmp_path / "out"
    err = rejected(name, ["--out", str(out), *flag], capsys)
    assert flag[0] in err, err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []  # no staging folder either


def test_out_that_is_a_file_or_a_foreign_folder_is_refused(tmp_path, capsys):
    f = tmp_path / "results.txt"
    f.write_text("mine")
    assert "is a file" in rejected("spatula_pulloff.py", ["--out", str(f)], capsys)
    foreign = tmp_path / "photos"
    foreign.mkdir()
    (foreign / "cat.jpg").write_text("meow")
    err = rejected("cantilever_demo.py", ["--out", str(foreign)], capsys)
    assert "--out" in err and "holds no warpgecko results" in err
    assert (foreign / "cat.jpg").read_text() == "meow" and f.read_text() == "mine"


def test_record_without_rerun_is_refused_before_the_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "rerun", None)  # `import rerun` raises; find_spec refuses it
    err = rejected("spatula_pulloff.py", ["--out", str(tmp_path / "o"), "--record", str(tmp_path / "o" / "r.rrd")],
                   capsys)
    assert "--record" in err and "pip install rerun-sdk==0.41.*" in err


def test_spatula_folder_without_the_fitted_law_is_refused(tmp_path, capsys):
    d = tmp_path / "sp"
    d.mkdir()
    data = json.loads(LAW.read_text())
    del data["tip_law"]
    (d / "spatula_pulloff.json").write_text(json.dumps(data))
    err = rejected("seta_pulloff.py", ["--out", str(tmp_path / "o"), "--spatula", str(d)], capsys)
    assert "--spatula" in err and "tip_law" in err
    (d / "spatula_pulloff.json").write_text("{not json")
    assert "--spatula" in rejected("seta_pulloff.py", ["--out", str(tmp_path / "o"), "--spatula", str(d)], capsys)


def test_u_max_below_the_release_says_what_it_needs(spatula_dir, tmp_path, capsys):
    u_C = json.loads(LAW.read_text())["tip_law"]["u_C_nm"]
    err = rejected("seta_pulloff.py", ["--out", str(tmp_path / "o"), "--spatula", str(spatula_dir), "--u-max",
                                       f"{0.9 * u_C}"], capsys)
    assert "--u-max" in err and f"> {u_C:.1f} nm" in err


def test_spatula_flags_conflict_with_a_stored_spatula(spatula_dir, tmp_path, capsys):
    err = rejected("seta_pulloff.py", ["--out", str(tmp_path / "o"), "--spatula", str(spatula_dir),
                                       "--spatula-param", "E=3"], capsys)
    assert "--spatula-param" in err


def test_every_flag_has_help_with_its_default():
    for name in SCRIPTS:
        ap = script(name).parser()
        text = ap.format_help()
        assert "usage:" in text and ap.description
        for action in ap._actions:
            if action.dest == "help":
                continue
            assert action.help and len(action.help) > 10, (name, action.dest)
            has_value = action.nargs != 0
            if has_value and not action.required:
                assert "default" in ap._get_formatter()._get_help_string(action).lower(), (name, action.dest)


def test_int_messages_read_an_int():
    from warpgecko.io.cli import positive

    with pytest.raises(Exception, match="must be an int > 0"):
        positive(int, "--n-pad")("0")


@pytest.mark.parametrize("name, flag", [(s, BAD[s][0]) for s in SCRIPTS])
def test_from_the_shell_the_checks_need_no_warp(name, flag, tmp_path):
    """One subprocess per script: --help works, and a bad flag is refused (rc 2, the flag named)
    with a `warp` that cannot be imported, i.e. before Warp would load."""
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "warp.py").write_text("raise ImportError('warp must not be imported before the checks')\n")
    env = {"PYTHONPATH": f"{fake}{':' + str(ROOT)}", "PATH": "/usr/bin:/bin"}
    help_ = subprocess.run([sys.executable, str(SCENARIOS / name), "--help"], capture_output=True, text=True,
                           timeout=60, env=env)
    assert help_.returncode == 0 and "--out" in help_.stdout, help_.stderr
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, str(SCENARIOS / name), "--out", str(tmp_path / "out"), *flag],
                         capture_output=True, text=True, timeout=60, env=env)
    wall = time.perf_counter() - t0
    assert res.returncode == 2 and flag[0] in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert not (tmp_path / "out").exists()
    print(f"{name} {' '.join(flag)}: rejected in {wall:.2f} s")


@pytest.mark.parametrize("sig, rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_says_so_in_one_line_and_leaves_nothing(sig, rc, tmp_path):
    """A run interrupted a second after its staging folder appears. The run is the 100 + 10 spatula
    (about a minute): the 40 + 8 one this test used fails at its first touch within a second or two
    (its relaxation "too slow", a coarse-mesh limit), so the signal raced the failure. The child
    gets SIGINT's default action: a pytest started in the background by a shell (``pytest &``)
    ignores SIGINT, its children inherit that, and the run went on to its end (rc 0, or the
    timeout below)."""
    out = tmp_path / "a" / "b"
    proc = subprocess.Popen([sys.executable, str(SCENARIOS / "spatula_pulloff.py"), "--out", str(out), "--n-pad", "100",
                             "--n-shaft", "10", "--du", "5", "--device", "cpu", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    staging = lambda: list((tmp_path / "a").glob(".b.staging-*")) if (tmp_path / "a").exists() else []  # noqa: E731
    while not staging() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    time.sleep(1.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == rc, err
    assert err.strip().splitlines()[-1] == "interrupted; unfinished results not written" and "Traceback" not in err, err
    assert not (tmp_path / "a").exists()
    # without --verbose: no Warp banner, CUDA-driver warning or module-load lines
    assert "initialized" not in err and "CUDA" not in err and "Module " not in err, err


def test_compare_runs_names_the_columns_only_one_run_holds(tmp_path):
    """A seta run with --check-stability has a column the other lacks: the shared columns are
    compared, the extra one is named, and a real difference still fails."""
    mod = script("compare_runs.py")
    rows = [("0.0", "0.0", "1"), ("0.1", "0.25", "2")]
    for name, extra, p_shift in (("a", False, 0.0), ("b", True, 0.0), ("c", False, 1e-6)):
        d = tmp_path / name
        d.mkdir()
        (d / "seta_pulloff.json").write_text(json.dumps({"P_max_uN": 0.25 + p_shift, "wall_s": 1.0}))
        head = "u_um,P_uN,n_attached" + (",negative_eigenvalues" if extra else "")
        lines = [",".join((u, str(float(p) + p_shift), n) + (("0",) if extra else ())) for u, p, n in rows]
        (d / "seta_pulloff.csv").write_text("\n".join([head] + lines) + "\n")
    out = tmp_path / "cmp.json"
    assert mod.main([str(tmp_path / "a"), str(tmp_path / "b"), "--name", "seta_pulloff", "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["csv_columns_in_one_run_only"] == ["negative_eigenvalues"]
    assert set(result["csv_columns_rel"]) == {"u_um", "P_uN", "n_attached"}
    assert mod.main([str(tmp_path / "a"), str(tmp_path / "c"), "--name", "seta_pulloff", "--out", str(out)]) == 1


def test_an_interrupted_batch_benchmark_keeps_the_sizes_it_finished(tmp_path, monkeypatch, capsys):
    """bench_spatula_batch.py writes after every size: Ctrl-C during the second size leaves the first
    one's row, marked incomplete (the batch itself is replaced by a stand-in: this is the script's
    bookkeeping, not the solver)."""
    import warpgecko.gecko.spatula_batch as spatula_batch
    from warpgecko.io.cli import run

    calls = []

    def stand_in(params, accuracy, **kw):
        calls.append(len(params))
        if len(calls) == 3:  # the warm-up run, B = 1, then B = 2 is interrupted
            raise KeyboardInterrupt
        return [{"status": "ok", "P_max_nN": 8.0 + i, "iterations_all_solves": 1, "reason": ""} for i in range(len(params))]

    monkeypatch.setattr(spatula_batch, "run_batch", stand_in)
    out = tmp_path / "b"
    rc = run(script("bench_spatula_batch.py").main, ["--out", str(out), "--sizes", "1,2", "--singles", "0", "--device",
                                                     "cpu", "--quiet"])
    assert rc == 130 and calls == [1, 1, 2]
    assert capsys.readouterr().err.strip().splitlines()[-1] == "interrupted; unfinished results not written"
    got = json.loads((out / "bench_spatula_batch.json").read_text())
    assert not got["complete"] and got["sizes_asked"] == [1, 2]
    assert [r["B"] for r in got["rows"]] == [1] and got["rows"][0]["P_max_nN_max"] == 8.0


def test_the_batch_benchmark_passes_its_route_and_mesh_to_every_run(tmp_path, monkeypatch):
    """--solver and the mesh flags reach every pull-off of bench_spatula_batch.py (the warm-up, the
    single runs and the batches) and its JSON's ``overrides``; without them no run gets any."""
    import warpgecko.gecko.spatula_batch as spatula_batch
    from warpgecko.io.cli import run

    seen = []

    def stand_in(params, accuracy, **kw):
        seen.append(kw)
        return [{"status": "ok", "P_max_nN": 8.0, "iterations_all_solves": 1, "reason": ""} for _ in params]

    monkeypatch.setattr(spatula_batch, "run_batch", stand_in)
    for extra, over in (([], {}), (["--solver", "relax", "--n-pad", "40"], {"solver": "relax", "n_pad": 40})):
        seen.clear()
        out = tmp_path / f"r{len(extra)}"
        argv = ["--out", str(out), "--sizes", "2", "--singles", "1", "--device", "cpu", "--quiet", *extra]
        assert run(script("bench_spatula_batch.py").main, argv) == 0 and len(seen) == 3
        assert all({k: kw[k] for k in kw if k not in ("device", "progress")} == over for kw in seen)
        assert json.loads((out / "bench_spatula_batch.json").read_text())["overrides"] == over


def test_the_batch_benchmark_compares_its_batches_with_the_same_variants_run_alone(tmp_path, monkeypatch, capsys):
    """bench_spatula_batch.py runs the first --singles variants alone, then each batch of the first B
    variants (variant i the same for every B): each row gives its per-variant time over the singles'
    mean and whether its copies of those variants equal their single runs (a stand-in pull-off whose
    P_max is a function of the variant's parameters, perturbed in batches where told to)."""
    import warpgecko.gecko.spatula_batch as spatula_batch
    from warpgecko.io.cli import run

    mod = script("bench_spatula_batch.py")
    assert mod.variants(2, 0.05, 1) == mod.variants(5, 0.05, 1)[:2]
    calls = []

    def stand_in(params, accuracy, **kw):
        calls.append(len(params))
        off = drift if len(params) > 1 else 0.0
        return [{"status": "ok", "P_max_nN": p.A_H / p.E + off, "iterations_all_solves": 7, "reason": ""} for p in params]

    monkeypatch.setattr(spatula_batch, "run_batch", stand_in)
    for drift, match in ((0.0, True), (1e-12, False)):
        calls.clear()
        out = tmp_path / f"b{drift}"
        argv = ["--out", str(out), "--sizes", "1,3", "--singles", "2", "--device", "cpu", "--quiet"]
        assert run(mod.main, argv) == 0 and calls == [1, 1, 1, 1, 3]  # warm-up, two singles, B = 1, B = 3
        got = json.loads((out / "bench_spatula_batch.json").read_text())
        assert got["complete"] and [s["variant"] for s in got["singles"]] == [0, 1]
        got_rows = [(r["B"], r["singles_compared"], r["singles_match"]) for r in got["rows"]]
        assert got_rows == [(1, 1, True), (3, 2, match)]
        mean = (got["singles"][0]["wall_s"] + got["singles"][1]["wall_s"]) / 2
        assert got["rows"][1]["over_singles"] == pytest.approx(got["rows"][1]["per_variant_s"] / mean)
        # a batch is compared with the single runs of its own variants only (B = 1: variant 0's)
        first = got["rows"][0]
        assert first["over_singles"] == pytest.approx(first["per_variant_s"] / got["singles"][0]["wall_s"])
        assert got["rows"][1]["iterations_sum"] == 21
        assert ("not bit for bit their single runs" in capsys.readouterr().out) is not match
        assert got["rows"][1]["singles_P_max_rel_diff"] == pytest.approx(
            max(drift / (p.A_H / p.E) for p in mod.variants(2, 0.05, 1)), rel=1e-3, abs=1e-300)
    # --bracket: the singles again after the batches; each batch against the mean of both runs
    calls.clear()
    drift = 0.0
    out = tmp_path / "bracket"
    argv = ["--out", str(out), "--sizes", "1,3", "--singles", "2", "--device", "cpu", "--quiet", "--bracket"]
    assert run(mod.main, argv) == 0 and calls == [1, 1, 1, 1, 3, 1, 1]
    got = json.loads((out / "bench_spatula_batch.json").read_text())
    assert got["complete"] and [s["variant"] for s in got["singles_after"]] == [0, 1]
    runs = [s["wall_s"] for s in got["singles"] + got["singles_after"]]
    row = got["rows"][1]
    assert row["over_singles"] == pytest.approx(row["per_variant_s"] / np.mean(runs))
    assert row["over_singles_first_pass"] == pytest.approx(row["per_variant_s"] / np.mean(runs[:2]))
    assert row["singles_repeat_match"] is True


def test_the_batch_benchmark_names_the_variants_that_failed(tmp_path, monkeypatch, capsys):
    """A batch row lists the indices of its failed copies (``failed_variants``) and the printed
    line names them, so that a failure seen in a large batch can be rerun alone."""
    import warpgecko.gecko.spatula_batch as spatula_batch
    from warpgecko.io.cli import run

    mod = script("bench_spatula_batch.py")
    bad = mod.variants(3, 0.05, 1)[1]

    def stand_in(params, accuracy, **kw):
        return [{"status": "failed", "reason": "NotConverged: stand-in"} if p == bad else
                {"status": "ok", "P_max_nN": 1.0, "iterations_all_solves": 1, "reason": ""} for p in params]

    monkeypatch.setattr(spatula_batch, "run_batch", stand_in)
    out = tmp_path / "b"
    assert run(mod.main, ["--out", str(out), "--sizes", "1,3", "--singles", "0", "--device", "cpu", "--quiet"]) == 0
    rows = json.loads((out / "bench_spatula_batch.json").read_text())["rows"]
    assert [(r["failed"], r["failed_variants"]) for r in rows] == [(0, []), (1, [1])]
    assert "1 failed (variants 1)" in capsys.readouterr().out


def test_an_interrupted_accuracy_sweep_keeps_the_runs_it_finished(tmp_path, monkeypatch, capsys):
    """accuracy_vs_time.py writes after every run: Ctrl-C during the third setting leaves the
    reference and the second, with their errors, marked incomplete; the finished sweep writes all,
    complete, with its plot (each pull-off replaced by a stand-in: the script's bookkeeping)."""
    from warpgecko.io.cli import run

    mod = script("accuracy_vs_time.py")
    calls = []

    def stand_in(setting, device, du, progress):
        calls.append(setting["n_pad"])
        if len(calls) == stop_at:
            raise KeyboardInterrupt
        return dict(setting, n_shaft=35, device=device, du_nm=du, ok=True, P_max_nN=8.0 + 1.0 / setting["n_pad"],
                    u_jump_off_nm=184.0, u_at_P_max_nm=158.0, H_sp_nm=670.0, iterations=1, solves=1, message="",
                    wall_s=0.1 * len(calls))

    monkeypatch.setattr(mod, "run_one", stand_in)
    argv = ["--meshes", "75,150,300", "--families", "mesh", "--device", "cpu", "--quiet"]
    out = tmp_path / "a"
    stop_at = 3  # the reference (300, Newton), mesh 75, then mesh 150 is interrupted
    assert run(mod.main, ["--out", str(out), *argv]) == 130 and calls == [300, 75, 150]
    assert capsys.readouterr().err.strip().splitlines()[-1] == "interrupted; unfinished results not written"
    got = json.loads((out / "accuracy_vs_time.json").read_text())
    assert not got["complete"] and got["settings_planned"] == 4 and [r["n_pad"] for r in got["rows"]] == [300, 75]
    assert got["rows"][1]["err_P_max_rel"] == pytest.approx((1 / 75 - 1 / 300) / (8 + 1 / 300))
    assert not (out / "accuracy_vs_time.png").exists()
    calls.clear()
    stop_at = 0
    assert run(mod.main, ["--out", str(out), *argv]) == 0 and calls == [300, 75, 150, 300]
    got = json.loads((out / "accuracy_vs_time.json").read_text())
    assert got["complete"] and len(got["rows"]) == 4 and (out / "accuracy_vs_time.png").exists()


def test_the_accuracy_sweep_solves_its_reference_by_the_reference_presets_route(tmp_path, monkeypatch):
    """The sweep's reference runs the `reference` preset's route (Newton, the implicit pseudo-time
    relaxation where Newton alone fails) on the finest mesh: Newton with the strict explicit
    relaxation alone stops as "too slow" at the 600-element mesh's first touch (docs/accuracy.md;
    the GPU lease of 2026-12-24 met it through the script's defaults)."""
    from warpgecko.gecko.presets import spatula_preset
    from warpgecko.io.cli import run
    from warpgecko.solvers.route import route_settings

    mod = script("accuracy_vs_time.py")
    seen = []

    def stand_in(setting, device, du, progress):
        seen.append(setting)
        return dict(setting, n_shaft=35, device=device, du_nm=du, ok=True, P_max_nN=8.0, u_jump_off_nm=184.0,
                    u_at_P_max_nm=158.0, H_sp_nm=670.0, iterations=1, solves=1, message="", wall_s=0.1)

    monkeypatch.setattr(mod, "run_one", stand_in)
    argv = ["--out", str(tmp_path / "a"), "--meshes", "75,150", "--families", "", "--presets", "", "--device", "cpu",
            "--quiet"]
    assert run(mod.main, argv) == 0 and len(seen) == 1
    assert seen[0]["family"] == "reference" and seen[0]["n_pad"] == 150
    assert route_settings(seen[0]) == route_settings(spatula_preset("reference"))


def test_an_interrupted_relaxation_benchmark_keeps_what_it_measured(tmp_path, monkeypatch, capsys):
    """bench_relaxation.py writes after every measurement: Ctrl-C in the first time-to-equilibrium
    solve leaves Newton's rows, marked incomplete, and no plot."""
    from warpgecko.io.cli import run

    mod = script("bench_relaxation.py")

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(mod, "solve_time", interrupted)
    out = tmp_path / "b"
    argv = ["--out", str(out), "--nodes", "16", "--methods", "viscous", "--no-pyelastica", "--device", "cpu"]
    assert run(mod.main, argv) == 130
    capsys.readouterr()
    got = json.loads((out / "bench_relaxation.json").read_text())
    assert not got["complete"] and [r["what"] for r in got["rows"]] == ["newton", "newton-5-steps"]
    assert got["rows"][1]["tip_error_rel"] < 1e-12 and not (out / "bench_relaxation.png").exists()


def test_an_interrupted_convergence_study_keeps_what_it_measured(tmp_path, monkeypatch, capsys):
    """convergence_study.py writes after every run: Ctrl-C in the second leaves the first row,
    marked incomplete (the routes replaced by a stand-in that returns the unloaded state)."""
    from types import SimpleNamespace

    import warpgecko.verification as verification
    from warpgecko.io.cli import run

    calls = []

    def routes(scene):
        def solve():
            calls.append(scene.model.n_nodes)
            if len(calls) == 2:
                raise KeyboardInterrupt
            return SimpleNamespace(converged=False, method="stand-in", message="not solved", state=scene.state(),
                                   iterations=0, history=[], tolerances=SimpleNamespace(force=1.0, displacement=1.0))
        return {name: solve for name in ("newton", "route", "relax")}

    monkeypatch.setattr(verification, "default_routes", routes)
    out = tmp_path / "c"
    argv = ["--out", str(out), "--cases", "mixed-soft-root", "--device", "cpu"]
    assert run(script("convergence_study.py").main, argv) == 130 and calls == [21, 41]
    capsys.readouterr()
    got = json.loads((out / "convergence.json").read_text())
    assert not got["complete"] and len(got["rows"]) == 1
    row = got["rows"][0]
    assert row["n_elements"] == 20 and not row["converged"] and row["tip_error_over_L"] > 0

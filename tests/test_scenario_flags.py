"""Bad input everywhere (issue 5): every scenario rejects a bad flag with a message naming it and
its allowed range, exits non-zero and leaves nothing in --out."""
import subprocess
import sys
from pathlib import Path

import pytest

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

BAD = {
    "spatula_pulloff.py": [["--n-pad", "0"], ["--n-shaft", "-3"], ["--du", "-2"], ["--tol", "nan"],
                           ["--adhesion", "glue"], ["--solver", "euler"], ["--method", "leapfrog"],
                           ["--accuracy", "perfect"], ["--tangent", "secant"], ["--quadrature", "simpson"], ["--device", "tpu"],
                           ["--record", "x.txt"], ["--newton-first", "-1"]],
    "seta_pulloff.py": [["--du", "0"], ["--u-max", "-1"], ["--n-per-branch", "0"], ["--tol", "inf"],
                        ["--spatula-n-pad", "2.5"], ["--solver", "euler"], ["--device", "cuda:x"],
                        ["--spatula", "/nonexistent/spatula"], ["--record", "x.txt"], ["--newton-first", "2.5"]],
    "bench_relaxation.py": [["--nodes", "336,0"], ["--batch", "0"], ["--methods", "kinetic,leapfrog"],
                            ["--tol", "-1e-8"], ["--max-solve-s", "0"], ["--device", "gpu"]],
    "accuracy_vs_time.py": [["--meshes", "75,-1"], ["--tols", "1e-3,0"], ["--tol-mesh", "0"], ["--du", "0"],
                            ["--methods", "newton"], ["--presets", "slow"], ["--families", "all"],
                            ["--reference-mesh", "-5"], ["--device", "tpu"]],
    "cantilever_demo.py": [["--elements", "0"], ["--load", "-5"], ["--device", "tpu"]],
}
CASES = [(script, flag) for script, flags in BAD.items() for flag in flags]


@pytest.mark.parametrize("script, flag", CASES, ids=[f"{s}{' '.join(f)}" for s, f in CASES])
def test_bad_flag_is_named_and_nothing_is_written(script, flag, tmp_path):
    out = tmp_path / "out"
    res = subprocess.run([sys.executable, str(SCENARIOS / script), "--out", str(out), *flag],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode != 0
    assert flag[0] in res.stderr or flag[0].lstrip("-").replace("-", "_") in res.stderr, res.stderr[-2000:]
    assert not out.exists() or not any(out.iterdir())


def test_a_killed_run_leaves_nothing_half_written(tmp_path):
    """SIGTERM during the computation: the staging folder and the folders the run created go."""
    import signal
    import time

    out = tmp_path / "a" / "b"
    proc = subprocess.Popen([sys.executable, str(SCENARIOS / "spatula_pulloff.py"), "--out", str(out), "--n-pad", "40",
                             "--n-shaft", "8", "--device", "cpu", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not (out.exists() and any(out.iterdir())) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert proc.poll() is None, "the run ended before it could be killed"
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) != 0
    assert not (tmp_path / "a").exists()

"""The public API a newcomer meets (issue 10, item 6): the README's example runs and agrees with
Newton, the core classes say their units and argument shapes, bad shapes are refused by name, and
``import warpgecko`` loads Warp only when an engine name is used."""
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import warpgecko

ROOT = Path(__file__).resolve().parents[1]


def test_readme_example_runs_and_agrees_with_newton(capsys):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## The engine in ten lines.*?```python\n(.*?)```", text, re.S).group(1)
    assert len([ln for ln in block.splitlines() if ln.strip() and not ln.startswith(("import", "from"))]) <= 10
    scope = {}
    exec(compile(block, "README.md", "exec"), scope)
    x_r, x_n = scope["relaxed"].state.positions(), scope["newton"].state.positions()
    assert np.abs(x_r - x_n).max() / 1000.0 < 1e-7
    assert x_r[50, 2] < -0.5 * 1000.0  # a large deflection, as the text says
    assert "tip (nm):" in capsys.readouterr().out


@pytest.mark.parametrize("name, words", [
    ("RodNetwork", ["nm", "(n, 3)", "Section"]), ("Model", ["copies", "dtype", "device"]),
    ("Scene", ["force_scale", "nN", "length_scale", "nm"]), ("Clamp", ["nm", "(n_copies, 3)", "aJ"]),
    ("PointLoad", ["nN", "(3,)", "(n, 3)"]), ("Relaxation", ["tol", "method", "SolveResult"]),
    ("Newton", ["float64", "SolveResult"]),
])
def test_core_classes_say_units_and_shapes(name, words):
    doc = getattr(warpgecko, name).__doc__ or ""
    for w in words:
        assert w in doc, (name, w)


def test_point_load_refuses_a_wrong_shape_by_name():
    from warpgecko.cantilever import cantilever

    m = cantilever(4).model
    for bad in [(1.0, 2.0), np.ones((3, 3)), np.ones((1, 3))]:
        with pytest.raises(ValueError, match=r"PointLoad value must be .*\(3,\).*\(2, 3\).*nN"):
            warpgecko.PointLoad(m, [1, 2], bad)
    warpgecko.PointLoad(m, [1, 2], np.ones((2, 3)))
    warpgecko.PointLoad(m, [1, 2], (0.0, 0.0, 1.0))


def test_every_public_name_resolves_and_warp_loads_on_first_use():
    for name in warpgecko.__all__:
        assert getattr(warpgecko, name).__name__ == name
    assert set(warpgecko.__all__) <= set(dir(warpgecko))
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        warpgecko.Nope  # noqa: B018
    code = ("import sys, warpgecko, warpgecko.io.cli, warpgecko.io.outputs, warpgecko.gecko.tip_law; "
            "assert 'warp' not in sys.modules, 'warp loaded early'; "
            "from warpgecko import Scene; assert 'warp' in sys.modules; print('OK')")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and res.stdout.strip() == "OK", res.stderr

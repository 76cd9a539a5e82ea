"""Bad input everywhere (issue 5): the public builders, protocols and solvers reject bad values
with a ValueError naming the parameter and its allowed range (the rod engine's own checks are in
test_engine.py, the spatula's parameters in test_spatula.py)."""
import pytest

from warpgecko import Newton, Relaxation
from warpgecko.cantilever import cantilever
from warpgecko.gecko.presets import spatula_preset
from warpgecko.gecko.spatula_pulloff import PulloffConfig
from warpgecko.gecko.seta import SetaParams
from warpgecko.gecko.seta_pulloff import SetaConfig
from warpgecko.gecko.spatula import SpatulaParams, build_spatula


@pytest.fixture(scope="module")
def scene():
    return cantilever(4).scene


CASES = {
    "n_elements": lambda s: cantilever(0),
    "length": lambda s: cantilever(4, length=-1.0),
    "tip_force": lambda s: cantilever(4, tip_force=(float("nan"), 0.0, 0.0)),
    "copies": lambda s: cantilever(4, copies=0),
    "device": lambda s: cantilever(4, device="tpu"),
    "dtype": lambda s: cantilever(4, dtype="float16"),
    "n_per_branch": lambda s: SetaParams(n_per_branch=0),
    "H_sp": lambda s: SetaParams(H_sp=-1.0),
    "du": lambda s: PulloffConfig(du=0.0),
    "u_push": lambda s: PulloffConfig(u_push=10.0),
    "predictor_rows": lambda s: PulloffConfig(predictor_rows=4),
    "locate_solver": lambda s: PulloffConfig(locate_solver="relax"),
    "du (nm)": lambda s: SetaConfig(du=0.0),
    "steps_after_release": lambda s: SetaConfig(steps_after_release=-1),
    "method": lambda s: Relaxation(s, method="leapfrog"),
    "tol (relative residual)": lambda s: Relaxation(s, tol=0.0),
    "max_iter": lambda s: Relaxation(s, max_iter=0),
    "mass_safety": lambda s: Relaxation(s, mass_safety=0.5),
    "masses": lambda s: Relaxation(s, masses="lumped"),
    "tangent": lambda s: Newton(s, tangent="secant"),
    "tol must": lambda s: Newton(s, tol=-1.0),
    "copies must": lambda s: build_spatula(SpatulaParams(n_pad=4, n_shaft=2), copies=0),
    "accuracy": lambda s: spatula_preset("perfect"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_value_is_named_with_its_range(name, scene):
    with pytest.raises(ValueError, match=name.replace("(", r"\(").replace(")", r"\)")) as err:
        CASES[name](scene)
    assert any(w in str(err.value) for w in ("must be", "must list", "one of")), str(err.value)

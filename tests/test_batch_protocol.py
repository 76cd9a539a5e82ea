"""The batched pull-off protocol (issue 11, item 3) against single runs, on a coarse mesh (100 + 10
elements, 5 nm steps, the Newton route of the ``fast`` preset).

Slow (a batch of 4 and 2 single runs: about 15 min on 2 busy cores), so it runs only with
WARPGECKO_SLOW_TESTS=1; tests/test_batch.py checks the per-copy solvers themselves in seconds."""
import os

import pytest

from warpgecko.gecko.spatula import SpatulaParams
from warpgecko.gecko.spatula_batch import run_batch

pytestmark = pytest.mark.skipif(os.environ.get("WARPGECKO_SLOW_TESTS") != "1",
                                reason="slow protocol runs: set WARPGECKO_SLOW_TESTS=1")
MESH = {"n_pad": 100, "n_shaft": 10, "du": 5.0}
BASE = SpatulaParams()
STICKY = BASE.with_(A_H=0.13)  # 30 % more adhesion energy (the LJ energy scales with A_H)
SOFT = BASE.with_(E=BASE.E / 1e3)  # does not converge (tests/test_hard_cases.py)
NUMBERS = ("P_max_nN", "u_at_P_max_nm", "u_jump_off_nm", "u_release_nm", "u_free_nm", "u_jump_to_contact_nm",
           "H_sp_nm", "n_rows", "iterations_total")


@pytest.fixture(scope="module")
def runs():
    batch = run_batch([BASE, STICKY, SOFT, BASE], progress=False, **MESH)
    singles = [run_batch([p], progress=False, **MESH)[0] for p in (BASE, STICKY)]
    return batch, singles


def test_each_copy_equals_its_single_run_bit_for_bit(runs):
    batch, singles = runs
    for b, s in zip(batch[:2], singles):
        assert b["status"] == s["status"] == "ok", (b["reason"], s["reason"])
        assert {k: b[k] for k in NUMBERS} == {k: s[k] for k in NUMBERS}
        assert b["states"] == s["states"] and b["tip_law"] == s["tip_law"]


def test_identical_copies_give_identical_results_wherever_they_stand(runs):
    batch, _ = runs
    assert batch[3] == batch[0]


def test_a_failing_copy_is_reported_and_poisons_none(runs):
    batch, _ = runs
    assert batch[2]["status"] == "failed" and "NotConverged" in batch[2]["reason"]
    assert set(batch[2]) == {"status", "reason"}


def test_P_max_rises_with_the_adhesion_energy(runs):
    batch, _ = runs
    assert batch[1]["P_max_nN"] > batch[0]["P_max_nN"] > 0

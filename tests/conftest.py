import os
from pathlib import Path

import numpy as np
import pytest
import warp as wp

# scenario scripts run by the tests in subprocesses import this checkout, not an installed copy of
# warpgecko that may be older (README: `pip install .` is a regular install)
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(Path(__file__).resolve().parents[1]),
                                                       os.environ.get("PYTHONPATH")) if p)

wp.config.log_level = wp.LOG_WARNING  # no banner or module-load lines (warp 1.19 has no config.quiet)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)

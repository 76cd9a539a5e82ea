import numpy as np
import pytest
import warp as wp

wp.config.log_level = wp.LOG_WARNING  # no banner or module-load lines (warp 1.19 has no config.quiet)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)

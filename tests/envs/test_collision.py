"""lsd_envs.collision: python-fcl and the vectorized numpy checker agree on random point queries."""

import numpy as np
import pytest

from lsd_envs.collision import FCLBoxWorld
from planners.core.boxes import BoxObstacles


@pytest.mark.parametrize("d", [2, 3])
def test_fcl_and_numpy_agree_on_100k_points(d):
    rng = np.random.default_rng(d)
    lo = rng.random((10, d)) * 0.8
    hi = lo + rng.uniform(0.1, 0.25, (10, d))
    numpy_checker = BoxObstacles(lo, hi)
    fcl_checker = FCLBoxWorld(lo, hi)
    pts = rng.random((100_000, d))
    a = numpy_checker.is_valid(pts)
    b = fcl_checker.is_valid(pts)
    assert 0.2 < a.mean() < 0.95
    assert np.array_equal(a, b), f"{np.sum(a != b)} disagreements"

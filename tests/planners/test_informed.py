"""Informed sampling: the spheroid holds the whole informed set, draws are uniform over it, and
Informed RRT* (``RRTStar(informed=True)``) plans valid paths no costlier than plain RRT*'s."""

import numpy as np
import pytest
from small_problems import ten_boxes

from planners.conformance import check_result
from planners.core import BallGoal, BoxGoal
from planners.errors import InvalidInput, SamplerExhausted
from planners.rrt_star import RRTStar
from planners.samplers.informed import InformedSet, _rotation_to


def _brute(start, goal, cost, x):
    """The informed set's definition, computed independently: |x - s| + dist(x, goal ball) < c."""
    to_goal = np.maximum(np.linalg.norm(x - goal.center, axis=1) - goal.radius, 0.0)
    return np.linalg.norm(x - start, axis=1) + to_goal < cost


@pytest.mark.parametrize("d", [2, 3, 5])
def test_draws_are_uniform_over_exactly_the_informed_set(d):
    rng = np.random.default_rng(d)
    start, goal = np.full(d, 0.2), BallGoal(np.full(d, 0.7), 0.05)
    s = InformedSet(start, goal, np.zeros(d), np.ones(d))
    c_min = np.linalg.norm(goal.center - start) - goal.radius
    cost = 1.15 * c_min
    x = s.sample(rng, 20_000, cost)
    assert _brute(start, goal, cost, x).all() and ((x >= 0) & (x <= 1)).all()
    # the reference: rejection from a box around the spheroid, the same set by its definition
    box_lo, box_hi = np.full(d, -0.2), np.full(d, 1.1)
    ref = rng.uniform(box_lo, box_hi, size=(2_000_000, d))
    ref = ref[_brute(start, goal, cost, ref) & np.all((ref >= 0) & (ref <= 1), axis=1)]
    assert len(ref) > 5_000
    for k in range(d):                                  # every marginal's quantiles agree
        np.testing.assert_allclose(np.quantile(x[:, k], [0.1, 0.5, 0.9]), np.quantile(ref[:, k], [0.1, 0.5, 0.9]),
                                   atol=0.01)
    # every state of the set lies in the spheroid the draws come from (no part of it is never sampled)
    pts = rng.uniform(0, 1, size=(200_000, d))
    inside = _brute(start, goal, cost, pts)
    foci = np.linalg.norm(pts - start, axis=1) + np.linalg.norm(pts - goal.center, axis=1)
    assert inside.any() and (foci[inside] <= cost + goal.radius + 1e-12).all()
    np.testing.assert_array_equal(s.contains(pts, cost), inside)


@pytest.mark.parametrize("axis", [(0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)])
def test_axis_aligned_start_goal_pairs_fill_the_whole_spheroid(axis):
    """The goal straight above, below, left or right of the start: draws spread across the axis too."""
    start = np.array([0.5, 0.5]) - 0.35 * np.array(axis)
    goal = BallGoal(np.array([0.5, 0.5]) + 0.35 * np.array(axis), 0.05)
    s = InformedSet(start, goal, [0, 0], [1, 1])
    rng = np.random.default_rng(0)
    x = s.sample(rng, 20_000, 0.8)
    ref = rng.uniform(0, 1, size=(400_000, 2))
    ref = ref[_brute(start, goal, 0.8, ref)]
    assert _brute(start, goal, 0.8, x).all()
    np.testing.assert_allclose(x.std(axis=0), ref.std(axis=0), rtol=0.03)
    for d in (2, 3, 4):                                   # the map is orthonormal and sends e1 to the axis
        for k in range(d):
            e = np.zeros(d)
            e[k] = -1.0 if k % 2 else 2.0
            m = _rotation_to(e, d)
            np.testing.assert_allclose(m @ m.T, np.eye(d), atol=1e-12)
            np.testing.assert_allclose(m[:, 0], e / np.linalg.norm(e), atol=1e-12)


def test_spheroid_measure_and_the_unbeatable_cost():
    s = InformedSet([0.0, 0.0], BallGoal(np.array([1.0, 0.0]), 0.1), [-2, -2], [3, 2])
    a, c = 1.3 + 0.1, 1.0                                # transverse diameter c + r, foci 1 apart
    assert s.spheroid_measure(1.3) == pytest.approx(np.pi * (a / 2) * (np.sqrt(a * a - c * c) / 2))
    assert s.spheroid_measure(0.9) == 0.0                # the bound itself cannot be beaten
    with pytest.raises(SamplerExhausted):
        s.sample(np.random.default_rng(0), 5, 0.85)
    assert s.sample(np.random.default_rng(0), 0, 1.3).shape == (0, 2)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(InvalidInput, match="cost"):
            s.sample(np.random.default_rng(0), 5, bad)


def test_other_goals_use_the_ball_around_the_start():
    start = np.array([0.5, 0.5])
    s = InformedSet(start, BoxGoal(np.array([0.9, 0.9]), np.array([0.05, 0.05])), [0, 0], [1, 1])
    x = s.sample(np.random.default_rng(1), 5000, 0.3)
    r = np.linalg.norm(x - start, axis=1)
    assert r.max() < 0.3 and r.max() > 0.29 and np.quantile(r, 0.5) == pytest.approx(0.3 / np.sqrt(2), abs=0.01)
    partial = InformedSet([0.1, 0.1, 0.0], BallGoal(np.array([0.9, 0.9, 0.0]), 0.05, dims=[0, 1]),
                          [0, 0, -1], [1, 1, 1])
    y = partial.sample(np.random.default_rng(2), 2000, 1.2)
    assert partial.contains(y, 1.2).all() and (np.linalg.norm(y - [0.1, 0.1, 0.0], axis=1) < 1.2).all()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_informed_rrt_star_plans_valid_paths_no_costlier_on_average(seed):
    problem = ten_boxes()
    plain = RRTStar(problem, seed=seed).solve(n_samples=3000)
    informed = RRTStar(problem, seed=seed, informed=True).solve(n_samples=3000)
    check_result(problem, informed)                      # re-checked at 10x finer resolution
    assert informed.success and plain.success and informed.n_samples == 3000
    assert informed.cost <= plain.cost * 1.02


def test_informed_is_validated_and_off_by_default():
    problem = ten_boxes()
    assert RRTStar(problem).informed is False and RRTStar(problem).get_params()["informed"] is False
    with pytest.raises(InvalidInput, match="informed"):
        RRTStar(problem, informed="yes")

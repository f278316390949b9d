"""RRT*: conformance, known optima, budgets, configuration errors and the sampler hook."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from small_problems import UNIT, RecordingSampler, empty, one_box, ten_boxes, walled  # noqa: F401

from planners.conformance import check_result
from planners.core import (
    box_world_problem,
)
from planners.errors import InvalidInput
from planners.result import Status
from planners.rrt_star import RRTStar


def test_wall_not_solved_quickly():
    problem = walled()
    t0 = time.perf_counter()
    result = RRTStar(problem, seed=0).solve(n_samples=300)
    assert time.perf_counter() - t0 < 5.0
    assert result.status == Status.NOT_SOLVED
    assert result.path is None and math.isinf(result.cost)
    assert result.n_samples == 300 and result.n_used > 1
    assert np.all(result.info["nodes"][:, 0] < 0.45)
    check_result(problem, result)


def test_wall_with_time_limit_is_budget_exhausted():
    result = RRTStar(walled(), seed=0).solve(time_limit=0.1)
    assert result.status == Status.BUDGET_EXHAUSTED
    assert result.n_samples > 0


def test_empty_space_near_straight_line():
    problem = empty()
    optimum = math.dist(problem.start, problem.goal.center) - problem.goal.radius
    result = RRTStar(problem, seed=0).solve(n_samples=1500)
    assert result.success
    assert optimum - 1e-9 <= result.cost < 1.02 * optimum


def test_three_dimensions():
    problem = box_world_problem(([0, 0, 0], [1, 1, 1]), [([0.3, 0.3, 0.0], [0.7, 0.7, 1.0])],
                                [0.1, 0.1, 0.5], [0.9, 0.9, 0.5], 0.05)
    result = RRTStar(problem, seed=0).solve(n_samples=800)
    check_result(problem, result)
    assert result.success


def test_cost_equals_sum_of_edges_and_tree_is_consistent():
    problem = ten_boxes(2)
    result = RRTStar(problem, seed=4).solve(n_samples=1200)
    assert result.cost == problem.path_cost(result.path)
    nodes, parent, cost = result.info["nodes"], result.info["parent"], result.info["node_cost"]
    assert nodes.shape == (result.n_used, 2) and parent.shape == (result.n_used,)
    assert parent[0] == -1 and np.all(parent[1:] >= 0)
    edge = problem.connection.costs(nodes[parent[1:]], nodes[1:])
    # rewiring propagated every cost change to the descendants
    np.testing.assert_allclose(cost[1:], cost[parent[1:]] + edge, rtol=0, atol=1e-12)
    assert np.all(edge <= result.info["range"] + 1e-12)
    assert problem.check_motions(nodes[parent[1:]], nodes[1:]).all()


def test_time_limit_respected():
    t0 = time.perf_counter()
    result = RRTStar(ten_boxes(0), seed=0).solve(time_limit=0.2)
    elapsed = time.perf_counter() - t0
    assert elapsed < 0.2 + 0.5
    assert result.time_s >= 0.2
    assert result.status in (Status.SOLVED, Status.BUDGET_EXHAUSTED)
    check_result(ten_boxes(0), result)


def test_custom_sampler_is_used():
    problem = ten_boxes(3)
    sampler = RecordingSampler(2)
    result = RRTStar(problem, sampler, seed=None, sample_batch=50).solve(n_samples=1000)
    assert sampler.calls and sum(sampler.calls) == result.n_samples == 1000
    assert max(sampler.calls) <= 50
    check_result(problem, result)
    assert result.success


def test_no_goal_bias_still_solves():
    result = RRTStar(one_box(), seed=0, goal_bias=0.0).solve(n_samples=800)
    assert result.success


@pytest.mark.parametrize("kwargs", [
    {"range": 0.0}, {"range": -1.0}, {"range": float("nan")}, {"goal_bias": 1.0}, {"goal_bias": -0.1},
    {"eta": -1.0}, {"sample_batch": 0}, {"sample_batch": 2.5}, {"goal_samples": 0},
])
def test_bad_config_raises(kwargs):
    with pytest.raises(InvalidInput):
        RRTStar(one_box(), **kwargs)

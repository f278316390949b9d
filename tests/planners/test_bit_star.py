"""BIT*: conformance, the first batch's optimum, informed sampling, budgets, errors and the sampler hook."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from small_problems import UNIT, RecordingSampler, empty, one_box, ten_boxes, walled  # noqa: F401

from planners.bit_star import BITStar
from planners.conformance import check_result
from planners.core import (
    box_world_problem,
)
from planners.errors import InvalidInput
from planners.result import Status
from planners.samplers import UniformSampler


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_first_batch_finds_the_random_geometric_graph_optimum(seed):
    """With one batch and no solution yet, BIT* is lazy A* on the r-disc graph: it must match Dijkstra."""
    problem = ten_boxes(seed)
    result = BITStar(problem, seed=7, batch_size=300).solve(n_samples=300)
    assert result.info["batches"] == 1
    sampler = UniformSampler(problem)
    sampler.reset(7)
    states = np.concatenate([problem.start[None], problem.goal.center[None], sampler.sample(300)])
    graph = problem.connection.neighbor_graph(states, result.info["radius"])
    src = graph.sources()
    free = problem.check_motions(states[src], states[graph.indices])
    matrix = csr_matrix((graph.costs[free], (src[free], graph.indices[free])), shape=(len(states),) * 2)
    best = dijkstra(matrix, indices=0)[problem.goal.contains(states)].min()
    assert math.isclose(result.cost, best, rel_tol=1e-12) or (math.isinf(best) and not result.success)


def test_lazy_checks_are_few():
    problem = ten_boxes(0)
    result = BITStar(problem, seed=0).solve(n_samples=1000)
    graph_edges = problem.connection.neighbor_graph(result.info["nodes"], result.info["radius"]).n_edges
    assert result.success
    assert 0 < result.collision_checks < graph_edges + 2 * result.n_samples


def test_wall_not_solved_quickly():
    problem = walled()
    t0 = time.perf_counter()
    result = BITStar(problem, seed=0).solve(n_samples=400)
    assert time.perf_counter() - t0 < 5.0
    assert result.status == Status.NOT_SOLVED
    assert result.path is None and math.isinf(result.cost)
    assert result.n_samples == 400
    assert np.all(result.info["nodes"][:, 0] < 0.45)
    check_result(problem, result)


def test_wall_with_time_limit_is_budget_exhausted():
    result = BITStar(walled(), seed=0).solve(time_limit=0.1)
    assert result.status == Status.BUDGET_EXHAUSTED
    assert result.n_samples > 0


def test_empty_space_near_straight_line():
    problem = empty()
    optimum = math.dist(problem.start, problem.goal.center) - problem.goal.radius
    result = BITStar(problem, seed=0).solve(n_samples=3000)
    assert result.success
    assert optimum - 1e-9 <= result.cost < 1.03 * optimum


def test_three_dimensions():
    problem = box_world_problem(([0, 0, 0], [1, 1, 1]), [([0.3, 0.3, 0.0], [0.7, 0.7, 1.0])],
                                [0.1, 0.1, 0.5], [0.9, 0.9, 0.5], 0.05)
    result = BITStar(problem, seed=0).solve(n_samples=1000)
    check_result(problem, result)
    assert result.success


def test_informed_sampling_rejects_and_prunes():
    problem = ten_boxes(1)
    sampler = RecordingSampler(2)
    result = BITStar(problem, sampler, seed=None).solve(n_samples=3000)
    assert result.success
    # rejected draws count against the budget: the sampler saw exactly n_samples requests
    assert sum(sampler.calls) == result.n_samples == 3000
    assert result.info["rejected_informed"] > 0
    # every state kept after the last pruning could improve the solution that triggered it
    # (h_hat here is weaker than the planner's: 1.02 x the goal radius)
    states = np.concatenate([result.info["nodes"], result.info["samples"]])
    conn = problem.connection
    f_hat = conn.cost_from(problem.start, states) + np.maximum(
        conn.cost_to(states, problem.goal.center) - 1.02 * problem.goal.radius, 0.0)
    assert math.isfinite(result.info["pruned_at"])
    assert np.all(f_hat <= result.info["pruned_at"] + 1e-9)


def test_cost_equals_sum_of_edges_and_tree_is_consistent():
    problem = ten_boxes(2)
    result = BITStar(problem, seed=4).solve(n_samples=1500)
    assert result.cost == problem.path_cost(result.path)
    nodes, parent, cost = result.info["nodes"], result.info["parent"], result.info["node_cost"]
    assert nodes.shape == (result.n_used, 2) and parent.shape == (result.n_used,)
    assert parent[0] == -1 and np.all(parent[1:] >= 0)
    edge = problem.connection.costs(nodes[parent[1:]], nodes[1:])
    np.testing.assert_allclose(cost[1:], cost[parent[1:]] + edge, rtol=0, atol=1e-12)
    assert problem.check_motions(nodes[parent[1:]], nodes[1:]).all()


def test_time_limit_respected():
    t0 = time.perf_counter()
    result = BITStar(ten_boxes(0), seed=0).solve(time_limit=0.2)
    elapsed = time.perf_counter() - t0
    assert elapsed < 0.2 + 0.5
    assert result.time_s >= 0.2
    assert result.status in (Status.SOLVED, Status.BUDGET_EXHAUSTED)
    check_result(ten_boxes(0), result)


def test_custom_sampler_is_used():
    problem = ten_boxes(3)
    sampler = RecordingSampler(2)
    result = BITStar(problem, sampler, seed=None, batch_size=50).solve(n_samples=1000)
    assert sampler.calls and sum(sampler.calls) == result.n_samples == 1000
    assert max(sampler.calls) <= 50
    check_result(problem, result)
    assert result.success


@pytest.mark.parametrize("kwargs", [
    {"batch_size": 0}, {"batch_size": 1.5}, {"eta": -1.0}, {"eta": float("inf")}, {"goal_samples": 0},
])
def test_bad_config_raises(kwargs):
    with pytest.raises(InvalidInput):
        BITStar(one_box(), **kwargs)

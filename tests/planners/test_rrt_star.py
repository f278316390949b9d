"""RRT*: known optima, budgets, configuration errors, the sampler hook, and the compiled kernel against references."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from rrt_reference import ReferenceRRTStar
from small_problems import UNIT, RecordingSampler, empty, one_box, ten_boxes, walled  # noqa: F401

from lsd_envs.worlds import random_box_world
from planners import _rrt_kernel as K
from planners.conformance import check_result, independent_path_check
from planners.core import PlanningProblem, box_world_problem
from planners.core.motion import MotionValidator
from planners.errors import InvalidInput
from planners.result import Status
from planners.rrt_star import RRTStar


def test_wall_not_solved_quickly():
    problem = walled()
    RRTStar(problem).warm_up()  # compilation (a cold numba cache) is not the planner's time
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


# ------------------------------------------------------------- the compiled kernel against simple references
def _world(dim, seed):
    return random_box_world(dim, np.random.default_rng(seed)).to_problem()


REFERENCE_CASES = {"one_box": one_box, "ten_boxes": lambda: ten_boxes(2), "walled": walled,
                   "random3d": lambda: _world(3, 1), "empty3d": lambda: empty(3)}


@pytest.mark.parametrize("kwargs", [{}, {"range": 0.1}, {"eta": 1.0, "goal_bias": 0.2}], ids=["default", "range",
                                                                                            "eta"])
@pytest.mark.parametrize("name", sorted(REFERENCE_CASES))
def test_compiled_tree_equals_the_python_loop(name, kwargs):
    """Same targets, same nearest nodes, same parents and rewires as the plain Python RRT* it replaced."""
    problem = REFERENCE_CASES[name]()
    kw = {"eta": 0.1, "goal_samples": 1, **kwargs}
    for seed in (0, 1):
        ours = RRTStar(problem, seed=seed, **kw).solve(n_samples=400)
        ref = ReferenceRRTStar(problem, seed=seed, **kw).solve(n_samples=400)
        assert ours.status == ref.status and ours.n_used == ref.n_used and ours.n_samples == ref.n_samples
        np.testing.assert_array_equal(ours.info["parent"], ref.info["parent"])
        # 3-D distances may differ from numpy's in the last bit (summation order), nothing more
        np.testing.assert_allclose(ours.info["nodes"], ref.info["nodes"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(ours.info["node_cost"], ref.info["node_cost"], rtol=1e-12)
        assert ours.info["radius"] == pytest.approx(ref.info["radius"], rel=1e-12)
        if ours.success:
            assert ours.cost == pytest.approx(ref.cost, rel=1e-12)
        # lazy checks: never more edges than checking every near edge
        assert ours.collision_checks <= ref.collision_checks


class _PassThrough(MotionValidator):
    """The exact box validator behind another class: the planner must call it from Python."""

    def __init__(self, inner):
        super().__init__()
        self.inner = inner

    def check_motions(self, a, b):
        self.edges_checked += len(a)
        return self.inner.check_motions(a, b)


@pytest.mark.parametrize("dim", [2, 3])
def test_inline_checks_and_checks_through_the_problem_give_the_same_tree(dim):
    problem = _world(dim, 4)
    p = problem
    wrapped = PlanningProblem(p.space, p.validity, _PassThrough(p.motion), p.connection, p.start, p.goal,
                              conditioning=p.conditioning, boxes=p.boxes)
    a = RRTStar(problem, seed=2).solve(n_samples=1500)
    b = RRTStar(wrapped, seed=2).solve(n_samples=1500)
    assert RRTStar(problem)._inline_boxes() is not None and RRTStar(wrapped)._inline_boxes() is None
    np.testing.assert_array_equal(a.info["nodes"], b.info["nodes"])
    np.testing.assert_array_equal(a.info["parent"], b.info["parent"])
    assert a.cost == b.cost and a.status == b.status
    assert a.info["state_checks"] == b.info["state_checks"]
    assert b.collision_checks >= a.collision_checks  # the Python path checks whole near sets


@pytest.mark.parametrize("dim", [2, 3])
def test_large_tree_is_valid_and_path_passes_a_finer_independent_check(dim):
    problem = _world(dim, 7)
    result = RRTStar(problem, seed=0).solve(time_limit=0.3)
    assert result.success and result.n_used > 2000
    check_result(problem, result)
    # the planner checks exactly; re-check its path every 1e-4 along each segment
    assert independent_path_check(problem, result.path, planner_resolution=1e-3)
    nodes, parent, cost = result.info["nodes"], result.info["parent"], result.info["node_cost"]
    assert parent[0] == -1 and np.all((parent[1:] >= 0) & (parent[1:] < len(parent)))
    edge = problem.connection.costs(nodes[parent[1:]], nodes[1:])
    np.testing.assert_allclose(cost[1:], cost[parent[1:]] + edge, rtol=0, atol=1e-9)
    assert problem.check_motions(nodes[parent[1:]], nodes[1:]).all()
    assert problem.is_valid(nodes).all()
    # a tree: following parents from any node reaches the root (pointer jumping; a cycle never gets there)
    anc = parent.copy()
    anc[0] = 0
    for _ in range(40):
        anc = anc[anc]
    assert np.all(anc == 0)


@pytest.mark.parametrize("dim", [2, 3, 5])
def test_kd_tree_queries_equal_brute_force(dim):
    rng = np.random.default_rng(dim)
    n = 3000
    states = np.zeros((n, dim))
    states[:] = rng.random((n, dim))
    link = np.full((n, K.LINKS), -1, dtype=np.int64)
    for i in range(n):
        K.kd_insert(states, link, i)
    stack, bound = np.zeros(n + 1, dtype=np.int64), np.zeros(n + 1)
    idx, dist = np.zeros(n + 1, dtype=np.int64), np.zeros(n + 1)
    for q in rng.random((200, dim)) * 1.2 - 0.1:
        d = np.sqrt(((states - q) ** 2).sum(axis=1))
        assert K.kd_nearest(states, link, q, stack, bound) == int(np.argmin(d))
        r = float(rng.uniform(0.01, 0.3))
        m = K.kd_within(states, link, q, r, stack, idx, dist)
        assert sorted(idx[:m].tolist()) == np.flatnonzero(d <= r).tolist()
        np.testing.assert_allclose(dist[:m], d[idx[:m]], rtol=1e-15)


def test_goal_bias_targets_lie_on_the_goal_surface():
    for problem, count in ((empty(3), 65), (empty(2), 33), (_world(3, 0), None)):
        goal = problem.goal
        states = RRTStar(problem)._goal_states()
        assert len(states) == count if count else 1 < len(states) < 65  # (a box cuts this goal ball)
        assert np.array_equal(states[0], goal.center)
        assert np.allclose(np.linalg.norm(states[1:] - goal.center, axis=1), goal.radius, rtol=1e-8)
        assert goal.contains(states).all() and problem.is_valid(states).all()
        assert len(RRTStar(problem, goal_samples=1)._goal_states()) == 1

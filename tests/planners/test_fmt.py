import numpy as np
import pytest

from lsd_envs.worlds import random_box_world
from planners.conformance import check_result
from planners.errors import InvalidInput
from planners.fmt import FMTStar
from planners.result import Status
from planners.samplers.base import Sampler


def test_near_optimal_on_the_wall(wall_problem, wall_optimum):
    r = FMTStar(wall_problem, seed=0).solve(n_samples=4000)
    check_result(wall_problem, r)
    assert wall_optimum <= r.cost <= wall_optimum * 1.05


@pytest.mark.parametrize("seed", range(3))
def test_empty_space_cost_tends_to_straight_line(empty_problem, seed):
    r = FMTStar(empty_problem, seed=seed).solve(n_samples=4000)
    straight = np.hypot(0.8, 0.8) - 0.05
    assert r.success and straight <= r.cost <= straight * 1.03


def test_walled_off_goal_is_not_solved(walled_off_problem):
    r = FMTStar(walled_off_problem, seed=0).solve(n_samples=2000)
    assert r.status == Status.NOT_SOLVED and r.path is None and r.cost == np.inf
    assert r.time_s < 2.0


def test_lazy_and_eager_checks_give_the_same_tree():
    problem = random_box_world(2, 7).to_problem()
    eager = FMTStar(problem, seed=1, lazy=False).solve(n_samples=1500)
    lazy = FMTStar(problem, seed=1, lazy=True).solve(n_samples=1500)
    assert eager.status == lazy.status and eager.cost == lazy.cost
    assert np.array_equal(eager.info["parent"], lazy.info["parent"])
    assert lazy.collision_checks < eager.collision_checks  # lazy checks far fewer edges


def test_knn_variant_and_fixed_radius(wall_problem):
    assert FMTStar(wall_problem, seed=0, neighbors="knn").solve(n_samples=1000).success
    tiny = FMTStar(wall_problem, seed=0, radius=1e-3).solve(n_samples=200)
    assert tiny.status == Status.NOT_SOLVED


def test_tree_is_consistent(wall_problem):
    r = FMTStar(wall_problem, seed=2).solve(n_samples=1000)
    nodes, parent, cost = r.info["nodes"], r.info["parent"], r.info["cost_to_come"]
    child = np.flatnonzero(parent >= 0)
    edge = np.linalg.norm(nodes[child] - nodes[parent[child]], axis=1)
    assert np.allclose(cost[child], cost[parent[child]] + edge)
    assert wall_problem.check_motions(nodes[parent[child]], nodes[child]).all()


def test_bad_config():
    problem = random_box_world(2, 0).to_problem()
    with pytest.raises(InvalidInput, match="neighbors"):
        FMTStar(problem, neighbors="all")
    with pytest.raises(InvalidInput, match="problem"):
        FMTStar("not a problem")


def _reference_fmt(problem, states, radius):
    """FMT* exactly as the paper writes it, in plain Python: scan every neighbour of x for its best open parent."""
    n = states.shape[0]
    conn = problem.connection
    c = np.full((n, n), np.inf)
    for i in range(n):
        c[i] = conn.costs(np.repeat(states[i][None], n, 0), states)
    np.fill_diagonal(c, np.inf)
    near = c <= radius
    is_goal = problem.goal.contains(states)
    cost = np.full(n, np.inf)
    cost[0] = 0.0
    unvisited, open_, closed = set(range(1, n)), {0}, set()
    z = 0
    while not is_goal[z]:
        new = {}
        for x in [x for x in np.flatnonzero(near[z]) if x in unvisited]:
            ys = [y for y in open_ if near[y, x]]
            y = min(ys, key=lambda y: cost[y] + c[y, x])
            if problem.check_motions(states[y][None], states[x][None])[0]:
                new[x] = cost[y] + c[y, x]
        for x, v in new.items():
            cost[x] = v
            unvisited.discard(x)
            open_.add(x)
        open_.discard(z)
        closed.add(z)
        if not open_:
            return np.inf
        z = min(open_, key=lambda i: cost[i])
    return cost[z]


@pytest.mark.parametrize("seed", range(6))
def test_the_heap_search_matches_a_plain_scan_of_the_paper_algorithm(seed):
    """The kernel's per-node candidate heaps must find the same tree cost as the textbook scan."""
    problem = random_box_world(2, 100 + seed).to_problem()
    states = FMTStar(problem, seed=seed).solve(n_samples=250).info["nodes"]

    class Fixed(Sampler):
        dim = 2

        def sample(self, k):
            return states[1:k + 1]

    radius = 0.2
    r = FMTStar(problem, Fixed(), seed=seed, radius=radius).solve(n_samples=250)
    assert np.array_equal(r.info["nodes"], states)
    expected = _reference_fmt(problem, states, radius)
    assert np.isfinite(expected)
    assert (r.cost if r.success else np.inf) == pytest.approx(expected, rel=1e-12)

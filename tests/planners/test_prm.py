import heapq

import numpy as np
import pytest

from lsd_envs.worlds import random_box_world
from planners.conformance import check_result, independent_path_check
from planners.prm import PRMStar
from planners.result import Status


def brute_force_dijkstra(n, src, dst, w, start=0):
    adj = [[] for _ in range(n)]
    for a, b, c in zip(src, dst, w):
        adj[a].append((b, c))
    dist = [np.inf] * n
    dist[start] = 0.0
    heap = [(0.0, start)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for v, c in adj[u]:
            if d + c < dist[v]:
                dist[v] = d + c
                heapq.heappush(heap, (d + c, v))
    return np.array(dist)


def test_shortest_path_equals_brute_force_dijkstra():
    problem = random_box_world(2, 3).to_problem()
    r = PRMStar(problem, seed=0).solve(n_samples=500)
    g, free, nodes = r.info["graph"], r.info["edge_free"], r.info["nodes"]
    src, dst = g.sources()[free], g.indices[free]
    dist = brute_force_dijkstra(g.n, src, dst, g.costs[free])
    goal = problem.goal.contains(nodes)
    assert r.success and r.cost == pytest.approx(dist[goal].min(), rel=1e-9)
    # every graph edge marked free really is free (independent dense check)
    for a, b in list(zip(src, dst))[:200]:
        assert independent_path_check(problem, nodes[[a, b]])


def test_empty_space_within_three_percent(empty_problem):
    r = PRMStar(empty_problem, seed=0).solve(n_samples=4000)
    straight = np.hypot(0.8, 0.8) - 0.05
    assert straight <= r.cost <= straight * 1.03


def test_anytime_trace_non_increasing_and_reuses_checks(wall_problem, wall_optimum):
    r = PRMStar(wall_problem, seed=0, batch=250).solve(n_samples=2000)
    check_result(wall_problem, r)
    assert r.trace.shape == (8, 3) and np.all(np.diff(r.trace[:, 2][np.isfinite(r.trace[:, 2])]) <= 0)
    assert r.cost <= wall_optimum * 1.05


def test_time_limit_only(wall_problem):
    r = PRMStar(wall_problem, seed=0).solve(time_limit=0.3)
    assert r.success and r.time_s < 1.3 and r.n_samples >= 100


def test_walled_off(walled_off_problem):
    assert PRMStar(walled_off_problem, seed=0).solve(n_samples=1000).status == Status.NOT_SOLVED

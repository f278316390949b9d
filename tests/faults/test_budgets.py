"""D7: ``time_limit`` stops every planner within 10 % (+ 50 ms) of the limit, also with a huge ``n_samples``,
and a budget that is not binding changes nothing (same seed, same path, byte for byte)."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest

from lsd_envs.worlds import random_box_world
from planners.core import budget as budget_polls
from planners.core.connection import StraightLine, pairs_in_blocks
from planners.core.motion import DiscreteMotionValidator
from planners.errors import MemoryLimitExceeded
from planners.fmt import FMTStar
from planners.prm import PRMStar
from planners.registry import PLANNERS
from planners.result import Status
from planners.samplers import MixtureSampler, UniformSampler
from tests.planners.small_problems import double_integrator_problem, one_box, ten_boxes


def within(seconds: float, limit: float) -> bool:
    return seconds <= 1.1 * limit + 0.05


@pytest.fixture(scope="module")
def geo2d():
    return random_box_world(2, np.random.default_rng(0)).to_problem()


@pytest.mark.parametrize("planner", sorted(PLANNERS))
@pytest.mark.parametrize("n_samples, limit", [(200_000, 0.3), (100_000, 0.01)])
def test_time_limit_stops_every_planner(geo2d, planner, n_samples, limit):
    p = PLANNERS[planner](geo2d, seed=0)
    p.warm_up()  # compilation is outside the clock by design; keep it outside the wall-time check too
    t0 = time.perf_counter()
    result = p.solve(n_samples=n_samples, time_limit=limit)
    wall = time.perf_counter() - t0
    assert within(result.time_s, limit), (planner, result.time_s)
    assert within(wall, limit + 0.05), (planner, wall)  # + the free-space estimate and the result's assembly
    assert result.status in (Status.BUDGET_EXHAUSTED, Status.SOLVED)
    if result.status == Status.SOLVED:
        assert result.path is not None and np.isfinite(result.cost)


@pytest.mark.slow
@pytest.mark.parametrize("planner", [FMTStar, PRMStar])
@pytest.mark.parametrize("n_samples, limit", [(50_000, 0.5), (100_000, 0.01)])
def test_time_limit_kinodynamic(planner, n_samples, limit):
    p = planner(double_integrator_problem(), seed=0, max_memory="16G")
    p.warm_up()
    try:
        result = p.solve(n_samples=n_samples, time_limit=limit)
    except MemoryLimitExceeded:  # refused up front is the other honest answer
        return
    assert within(result.time_s, limit), result.time_s
    assert result.status in (Status.BUDGET_EXHAUSTED, Status.SOLVED)


def test_prm_keeps_the_best_path_of_finished_batches():
    p = PRMStar(ten_boxes(1), seed=0, batch=200)
    result = p.solve(n_samples=10**6, time_limit=0.3)
    assert within(result.time_s, 0.3)
    assert result.status == Status.SOLVED and result.n_samples < 10**6
    assert result.cost == pytest.approx(p.problem.path_cost(result.path))


@pytest.mark.parametrize("name", sorted(PLANNERS))
@pytest.mark.parametrize("make", [one_box, lambda: ten_boxes(1)], ids=["one_box", "ten_boxes"])
def test_a_loose_budget_changes_nothing(name, make):
    problem = make()
    a = PLANNERS[name](problem, seed=3).solve(n_samples=400)
    b = PLANNERS[name](problem, seed=3).solve(n_samples=400, time_limit=60.0)
    assert a.status == b.status and a.cost == b.cost and a.collision_checks == b.collision_checks
    assert (a.path is None and b.path is None) or a.path.tobytes() == b.path.tobytes()


@pytest.mark.parametrize("planner", [FMTStar, PRMStar])
def test_a_loose_budget_changes_nothing_kinodynamic_and_mixture(planner):
    problem = double_integrator_problem()
    runs = []
    for time_limit in (None, 60.0):
        mix = MixtureSampler.with_uniform(UniformSampler(problem, rng=9), problem, lam=0.5, seed=5)
        runs.append(planner(problem, mix, seed=3).solve(n_samples=300, time_limit=time_limit))
    a, b = runs
    assert a.status == b.status and a.cost == b.cost
    assert (a.path is None and b.path is None) or a.path.tobytes() == b.path.tobytes()


def test_large_graphs_under_a_deadline_are_the_same_graph():
    """The blocked neighbour graph (built where a deadline may stop it) has exactly query_pairs' edges."""
    rng = np.random.default_rng(1)
    states = rng.random((30_000, 2))
    line = StraightLine(2)
    plain = line.neighbor_graph(states, 0.02)
    with budget_polls.deadline(budget_polls.Budget(600.0)):
        blocked = line.neighbor_graph(states, 0.02)
    def edges(g):
        return sorted(zip(g.sources().tolist(), g.indices.tolist(), g.costs.tolist()))
    assert edges(plain) == edges(blocked)
    pairs = np.concatenate([np.stack(p, 1) for p in pairs_in_blocks(states[:3000], 0.05, target_pairs=500)])
    from scipy.spatial import cKDTree
    assert sorted(map(tuple, pairs.tolist())) == sorted(map(tuple, cKDTree(states[:3000]).query_pairs(
        0.05, output_type="ndarray").tolist()))


def test_discrete_checks_in_pieces_equal_one_batch(monkeypatch):
    problem = ten_boxes(2)
    check = DiscreteMotionValidator(problem.is_valid, StraightLine(2), resolution=0.003)
    rng = np.random.default_rng(0)
    a, b = rng.random((500, 2)), rng.random((500, 2))
    whole = check.check_motions(a, b)
    monkeypatch.setattr("planners.core.motion.MAX_CHECK_STATES", 97)
    assert np.array_equal(check.check_motions(a, b), whole)
    di = double_integrator_problem()
    x = di.space.sample_uniform(200, np.random.default_rng(2))
    whole = di.motion.check_motions(x[:100], x[100:])
    monkeypatch.setattr("planners.core.motion.MAX_CHECK_STATES", 50)
    assert np.array_equal(di.motion.check_motions(x[:100], x[100:]), whole)


@pytest.mark.slow
@pytest.mark.parametrize("planner", ["fmt", "prm"])
def test_cli_time_limit(tmp_path, planner):
    problem = tmp_path / "geo2d.json"
    subprocess.run([sys.executable, "-m", "lsd", "problem", "--env", "lsd/Geometric2D-v0", "--seed", "0", "-o",
                    str(problem)], check=True, capture_output=True)
    out = subprocess.run([sys.executable, "-m", "lsd", "plan", "--problem", str(problem), "--planner", planner,
                          "--samples", "200000", "--time-limit", "0.5", "--json"], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert within(result["time_s"], 0.5), result["time_s"]
    assert result["status"] in ("budget exhausted", "solved")

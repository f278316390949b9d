"""Problems, planners and samplers pickle (vector envs send problems between processes)."""

import pickle

import numpy as np
import pytest
from small_problems import double_integrator_problem, one_box, ten_boxes

from planners.registry import PLANNERS
from planners.samplers import HybridSampler, MixtureSampler, UniformSampler

PROBLEMS = {"box": one_box, "ten_boxes": ten_boxes, "double_integrator": double_integrator_problem}


@pytest.mark.parametrize("make", PROBLEMS.values(), ids=PROBLEMS.keys())
def test_problem_round_trips_and_behaves_the_same(make):
    problem = make()
    problem.free_measure()  # a cached estimate travels too
    copy = pickle.loads(pickle.dumps(problem))
    rng = np.random.default_rng(0)
    a = problem.space.sample_uniform(300, rng)
    b = problem.space.sample_uniform(300, rng)
    assert np.array_equal(copy.is_valid(a), problem.is_valid(a))
    assert np.array_equal(copy.check_motions(a, b), problem.check_motions(a, b))
    assert copy.free_measure() == problem.free_measure()
    assert np.array_equal(copy.connection.costs(a, b), problem.connection.costs(a, b))


@pytest.mark.parametrize("name", ["fmt", "prm"])
def test_planner_on_an_unpickled_problem_gives_the_same_result(name):
    problem = double_integrator_problem()
    first = PLANNERS[name](problem, seed=1).solve(n_samples=150)
    again = PLANNERS[name](pickle.loads(pickle.dumps(problem)), seed=1).solve(n_samples=150)
    assert first.status == again.status and first.cost == again.cost


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_planners_and_samplers_pickle_after_a_solve(name):
    problem = ten_boxes()  # not one box: the bridge test finds almost nothing there, and draws for seconds
    sampler = MixtureSampler.with_uniform(HybridSampler(problem, rng=0), problem, lam=0.5, seed=2)
    planner = PLANNERS[name](problem, sampler, seed=3)
    result = planner.solve(n_samples=200)
    assert result.success  # the copy must reproduce a path's cost, not inf
    copy = pickle.loads(pickle.dumps(planner))
    assert copy.solve(n_samples=200).cost == result.cost
    assert isinstance(pickle.loads(pickle.dumps(UniformSampler(problem, rng=0))), UniformSampler)

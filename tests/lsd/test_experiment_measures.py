"""The claim measures of the chain and iterative-retraining experiments, on rows made up to hold and to fail."""

from __future__ import annotations

import math

import pytest

from lsd.experiments.chain import _fast_beats_slow, _similar_gains
from lsd.experiments.multirobot import ROUNDS, _beats_uniform, _rounds_improve, _uniform_far, across_runs


def row(problem, sampler, n, cost, time_s=0.01, success=True, normalized=None):
    return {"problem": problem, "sampler": sampler, "n_samples": n, "success": success,
            "cost": cost if success else math.inf, "time_s": time_s,
            "normalized_cost": (normalized if normalized is not None else cost) if success else math.nan}


def test_every_run_of_the_iterative_retraining_experiment_shares_one_cost_reference():
    """across_runs reads normalized costs as they are: comparable across rounds only because the experiment puts
    all its runs in one cost group (run_experiment normalizes them together, tests/lsd/test_experiments.py)."""
    from lsd.experiments.multirobot import ITERATIVE_RETRAINING

    assert [sorted(g) for g in ITERATIVE_RETRAINING.cost_groups] == [sorted(r.name for r in ITERATIVE_RETRAINING.runs)]
    rows = {"a": [row(0, "uniform", 100, 2.0, normalized=2.0), row(1, "uniform", 100, 3.0, normalized=1.0)],
            "b": [row(0, "learned:0.5", 100, 1.0), row(1, "learned:0.5", 100, 3.0, success=False)]}
    stats = across_runs(rows)
    assert stats[("a", "uniform", 100)] == (1.0, pytest.approx(1.5))
    assert stats[("b", "learned:0.5", 100)] == (0.5, pytest.approx(1.0))


def rounds_rows(costs_by_round, uniform_cost, uniform_5000=1.02):
    rows = {"uniform": [row(p, s, n, uniform_cost) for p in range(4) for s in ("uniform", "hybrid") for n in (100, 200)],
            "uniform-5000": [row(p, "uniform", 5000, uniform_5000) for p in range(4)]}
    for name, cost in zip(ROUNDS, costs_by_round):
        rows[name] = [row(p, s, n, cost) for p in range(4) for s in ("learned:0.5", "learned:0.9") for n in (100, 200)]
    return rows


def test_rounds_measures_hold_and_fail():
    improving = rounds_rows([1.3, 1.2, 1.1, 1.0], uniform_cost=1.15)
    assert _rounds_improve(improving)[1] is True
    assert _beats_uniform(improving)[1] is True
    assert _uniform_far(improving)[1] is False  # uniform at 5000 is at 1.02 of the best, not above 1.5
    flat = rounds_rows([1.1, 1.1, 1.1, 1.09], uniform_cost=1.05, uniform_5000=1.8)
    assert _rounds_improve(flat)[1] is False
    assert _beats_uniform(flat)[1] is False
    assert _uniform_far(flat)[1] is True


def chain_rows(learned_cost, learned_success, uniform_cost):
    rows = []
    for p in range(10):
        for n, t in ((50, 0.03), (500, 0.34)):
            rows.append(row(p, "uniform", n, uniform_cost, time_s=t))
            rows.append(row(p, "hybrid", n, uniform_cost, time_s=t))
            for spec in ("learned:0.5", "learned:0.9"):
                rows.append(row(p, spec, n, learned_cost, time_s=t, success=p < 10 * learned_success))
    return {"fmt": rows}


def test_chain_measures_hold_and_fail():
    assert _fast_beats_slow(chain_rows(1.05, 1.0, 1.10))[1] is True
    assert _fast_beats_slow(chain_rows(1.05, 0.7, 1.10))[1] is False  # cheaper but solves fewer
    assert _fast_beats_slow(chain_rows(1.20, 1.0, 1.10))[1] is False
    assert _similar_gains(chain_rows(1.05, 1.0, 1.10))[1] is True
    assert _similar_gains(chain_rows(1.20, 1.0, 1.10))[1] is False


def test_a_uniform_that_is_never_slow_leaves_the_chain_claim_undecided():
    rows = chain_rows(1.0, 1.0, 1.1)
    for r in rows["fmt"]:
        r["time_s"] = 0.01
    assert _fast_beats_slow(rows)[1] is None

"""The v1 forms of the maze, λ-sweep, dependent-sets and iterative-retraining experiments: budgets, models and
refusals (issue #23)."""

from __future__ import annotations

import numpy as np

from lsd.experiments import EXPERIMENTS, Experiment, Run
from lsd.experiments.base import for_version
from lsd.experiments.maze import (
    BUDGETS,
    LEARNED,
    MAZE_GENERALIZATION,
    SUCCESS_NS,
    TEST,
    TRAIN,
    UNIFORM,
    V1_BUDGETS,
    grids,
    run_name,
)


def test_budgets_by_version_replace_the_budgets_on_that_version_only():
    run = Run("a", "lsd/Geometric2D-v0", ("uniform",), (50, 4000), budgets_by_version={"v1": (50, 1000)})
    experiment = Experiment("t", "Fig. 0", "test", (run, Run("b", "lsd/Geometric2D-v0", ("uniform",), (50, 4000))))
    v1 = for_version(experiment, "v1")
    assert [r.budgets for r in v1.runs] == [(50, 1000), (50, 4000)]
    assert [r.env_id for r in v1.runs] == ["lsd/Geometric2D-v1"] * 2
    assert [r.budgets for r in for_version(experiment, "v0").runs] == [(50, 4000), (50, 4000)]


def test_the_maze_experiment_stops_at_1000_on_v1_and_keeps_4000_on_v0():
    assert V1_BUDGETS == (100, 200, 500, 1000) and BUDGETS == (100, 200, 500, 4000)
    v1 = for_version(MAZE_GENERALIZATION, "v1")
    assert {r.budgets for r in v1.runs} == {V1_BUDGETS} and {r.budgets for r in MAZE_GENERALIZATION.runs} == {BUDGETS}
    assert {r.env_id for r in v1.runs} == {e.replace("-v0", "-v1") for e in TEST.values()}
    assert {r.model for r in v1.runs} == {model for model, _ in TRAIN.values()} | {None}  # the v0 maze models


def _rows(success, cost, n_cost):
    """rows_by_run with (3, 5) success at every success budget and normalized cost at ``n_cost``, 10 problems."""
    rows_by_run = {}
    for i, test in enumerate(TEST):
        for j, train in enumerate([*TRAIN, UNIFORM]):
            spec = UNIFORM if train == UNIFORM else LEARNED
            rows = []
            for p in range(10):
                for n in SUCCESS_NS:
                    ok = p < 10 * success[i][j]
                    rows.append({"problem": p, "sampler": spec, "n_samples": n, "success": ok, "time_s": 0.01,
                                 "cost": 2.0 if ok else float("nan"), "normalized_cost": 1.5})
                rows.append({"problem": p, "sampler": spec, "n_samples": n_cost, "success": True, "time_s": 0.01,
                             "cost": 2.0 * cost[i][j], "normalized_cost": cost[i][j]})
            rows_by_run[run_name(test, train)] = rows
    return rows_by_run


def test_on_v1_budgets_the_maze_claims_and_tables_read_cost_at_1000():
    success = [[1.0, 1.0, 1.0, 1.0, 1.0], [0.9, 1.0, 0.9, 0.9, 0.7], [0.6, 0.8, 0.9, 0.9, 0.5]]
    cost = [[1.02, 1.03, 1.04, 1.03, 1.10], [1.05, 1.03, 1.04, 1.03, 1.12], [1.09, 1.06, 1.04, 1.05, 1.20]]
    rows = _rows(success, cost, 1000)
    s, c, budgets = grids(rows)
    assert budgets == (500, 1000) and np.allclose(s, success) and np.allclose(c, cost)
    measured = [claim.measure(rows) for claim in MAZE_GENERALIZATION.claims]
    assert [verdict for _, verdict in measured] == [True, True, True]  # as with the same numbers at 4000
    assert "paired cost against uniform at N = 1000 below 1 in 12/12" in measured[0][0]
    assert "at N = 1000" in measured[1][0] and "at N = 1000" in measured[2][0]
    cost[2][1] = 1.21  # medium-trained costlier than uniform on high, and now the weakest there
    assert [claim.measure(_rows(success, cost, 1000))[1] for claim in MAZE_GENERALIZATION.claims] == [False, True, False]
    text = MAZE_GENERALIZATION.tables(rows)
    assert "**Paired cost against uniform at 1000 samples**" in text and "at 4000" not in text
    assert "**Within 5% of the reference at 1000 samples**" in text
    for n in SUCCESS_NS:
        assert f"**Solved at {n} samples**" in text


def test_the_maze_tables_without_a_cost_budget_beyond_the_success_budgets_show_success_only():
    rows = {name: [r for r in run_rows if r["n_samples"] <= 200]
            for name, run_rows in _rows([[1.0] * 5] * 3, [[1.0] * 5] * 3, 1000).items()}  # the quick form's grid
    text = MAZE_GENERALIZATION.tables(rows)
    assert "**Solved at 200 samples**" in text and "Paired cost" not in text and "Within 5%" not in text


def test_the_v1_experiments_keep_their_v0_definitions():
    for name in ("lambda-sweep", "dependent-sets"):
        v0, v1 = EXPERIMENTS[name], for_version(EXPERIMENTS[name], "v1")
        assert [r.budgets for r in v1.runs] == [r.budgets for r in v0.runs]
        assert all(r.env_id.endswith("-v1") for r in v1.runs) and all(r.env_id.endswith("-v0") for r in v0.runs)

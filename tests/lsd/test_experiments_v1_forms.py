"""The v1 forms of the maze, λ-sweep, dependent-sets and iterative-retraining experiments: budgets, models and
refusals (issue #23)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lsd.cli import main
from lsd.experiments import EXPERIMENTS, Experiment, Run
from lsd.experiments.base import EVALUATION_SEED, for_version, versioned_env
from lsd.experiments.dependent import V1_BUDGETS as DEPENDENT_V1_BUDGETS
from lsd.experiments.maze import (
    BUDGETS,
    LEARNED,
    MAZE_GENERALIZATION,
    SUCCESS_NS,
    TEST,
    TRAIN,
    UNIFORM,
    V1_BUDGETS,
    V1_PROBLEMS,
    grids,
    run_name,
)
from lsd.experiments.paper import LAMBDA_V1_BUDGETS
from lsd.shipped import MODELS, REFUSED_ON, shipped_model_dir
from planners.errors import ModelFileError
from wrappers.samplers import check_model_dir


def test_budgets_and_problems_by_version_replace_them_on_that_version_only():
    run = Run("a", "lsd/Geometric2D-v0", ("uniform",), (50, 4000), budgets_by_version={"v1": (50, 1000)},
              problems_by_version={"v1": 30})
    experiment = Experiment("t", "Fig. 0", "test", (run, Run("b", "lsd/Geometric2D-v0", ("uniform",), (50, 4000))))
    v1 = for_version(experiment, "v1")
    assert [r.budgets for r in v1.runs] == [(50, 1000), (50, 4000)] and [r.problems for r in v1.runs] == [30, 100]
    assert v1.runs[0].config(Path("out"), quick=False, workers=1).problems == 30
    assert v1.runs[0].config(Path("out"), quick=True, workers=1).problems == run.quick_problems
    assert [r.env_id for r in v1.runs] == ["lsd/Geometric2D-v1"] * 2
    assert [r.budgets for r in for_version(experiment, "v0").runs] == [(50, 4000), (50, 4000)]


def test_the_maze_experiment_stops_at_500_on_v1_and_keeps_4000_on_v0():
    assert V1_BUDGETS == (100, 200, 500) and BUDGETS == (100, 200, 500, 4000)
    v1 = for_version(MAZE_GENERALIZATION, "v1")
    assert {r.budgets for r in v1.runs} == {V1_BUDGETS} and {r.budgets for r in MAZE_GENERALIZATION.runs} == {BUDGETS}
    assert {r.problems for r in v1.runs} == {V1_PROBLEMS} and {r.problems for r in MAZE_GENERALIZATION.runs} == {100}
    assert {r.env_id for r in v1.runs} == {e.replace("-v0", "-v1") for e in TEST.values()}
    assert {r.model for r in v1.runs} == {f"{model}_v1" for model, _ in TRAIN.values()} | {None}  # the v1 models


def _rows(success, cost):
    """rows_by_run on the v1 grid (100, 200, 500): (3, 5) success at every budget, 10 problems, each solved
    problem's cost ``2 * cost`` and normalized cost ``cost``."""
    rows_by_run = {}
    for i, test in enumerate(TEST):
        for j, train in enumerate([*TRAIN, UNIFORM]):
            spec = UNIFORM if train == UNIFORM else LEARNED
            rows = []
            for p in range(10):
                for n in V1_BUDGETS:
                    ok = p < 10 * success[i][j]
                    rows.append({"problem": p, "sampler": spec, "n_samples": n, "success": ok, "time_s": 0.01,
                                 "cost": 2.0 * cost[i][j] if ok else float("nan"),
                                 "normalized_cost": cost[i][j] if ok else float("nan")})
            rows_by_run[run_name(test, train)] = rows
    return rows_by_run


def test_on_v1_budgets_the_maze_claims_and_tables_read_cost_at_500():
    success = [[1.0, 1.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0, 0.7], [0.8, 0.9, 0.9, 0.9, 0.5]]
    cost = [[1.02, 1.03, 1.04, 1.03, 1.10], [1.05, 1.03, 1.04, 1.03, 1.12], [1.09, 1.06, 1.04, 1.05, 1.20]]
    rows = _rows(success, cost)
    s, c, budgets = grids(rows)
    assert budgets == (500, 500) and np.allclose(s, success) and np.allclose(c, cost)
    measured = [claim.measure(rows) for claim in MAZE_GENERALIZATION.claims]
    assert [verdict for _, verdict in measured] == [True, True, True]
    assert "paired cost against uniform at N = 500 below 1 in 12/12" in measured[0][0]
    assert "at N = 500 at most" in measured[1][0] and "at N = 500:" in measured[2][0]
    cost[2][1] = 1.21  # medium-trained costlier than uniform on high, and now the weakest there
    assert [claim.measure(_rows(success, cost))[1] for claim in MAZE_GENERALIZATION.claims] == [False, True, False]
    text = MAZE_GENERALIZATION.tables(rows)
    assert "**Paired cost against uniform at 500 samples**" in text and "4000" not in text
    assert "**Within 5% of the reference at 500 samples**" in text and "| high | 80% [" in text
    for n in SUCCESS_NS:
        assert f"**Solved at {n} samples**" in text


def test_the_lambda_sweep_on_v1_stops_at_500_with_the_v0_models():
    v0, v1 = EXPERIMENTS["lambda-sweep"], for_version(EXPERIMENTS["lambda-sweep"], "v1")
    assert [r.budgets for r in v1.runs] == [LAMBDA_V1_BUDGETS] * 2 and v0.runs[0].budgets[-1] == 2000
    assert [r.env_id for r in v1.runs] == ["lsd/NarrowPassage-v1", "lsd/Spacecraft-v1"]
    assert [r.model for r in v1.runs] == [r.model for r in v0.runs]


def test_the_dependent_sets_on_v1_use_the_pair_trained_on_the_same_spread_v1_data():
    v0, v1 = EXPERIMENTS["dependent-sets"], for_version(EXPERIMENTS["dependent-sets"], "v1")
    assert [r.model for r in v1.runs] == ["narrow_passage_single_v1", "narrow_passage_dependent_v1"]
    assert {r.env_id for r in v1.runs} == {"lsd/NarrowPassage-v1"} and {r.env_id for r in v0.runs} == {
        "lsd/NarrowPassage-v0"}
    assert {r.budgets for r in v1.runs} == {DEPENDENT_V1_BUDGETS} and 100 in DEPENDENT_V1_BUDGETS
    assert {r.problems for r in v1.runs} == {50} and {r.problems for r in v0.runs} == {100}
    manifests = []
    for run in v1.runs:
        meta = check_model_dir(shipped_model_dir(run.model), run.env_id, seed=EVALUATION_SEED)
        manifest = json.loads((shipped_model_dir(run.model) / "data_manifest.json").read_text())
        assert manifest["settings"]["env_id"] == "lsd/NarrowPassage-v1"
        assert manifest["settings"]["phases"] == "spread" and manifest["settings"]["dependent"] == 3
        assert manifest["settings"]["first_seed"] + manifest["settings"]["n_problems"] <= EVALUATION_SEED
        manifests.append((manifest["dataset_sha256"], meta["data_manifest_hash"]))
        assert meta["metadata"]["dependent"] == (3 if "dependent" in run.model else 1)
    assert manifests[0] == manifests[1]  # one dataset
    assert "`narrow_passage_dependent_v1`: spread, 48 states per plan" in " ".join(v1.notes)


def test_the_models_declared_refused_on_v1_are_refused_and_the_list_and_the_run_say_why(tmp_path, capsys,
                                                                                        monkeypatch):
    assert REFUSED_ON["v1"]  # MultiRobot3 rounds 2-3 have no v1 version
    for version, models in REFUSED_ON.items():
        for name in models:
            with pytest.raises(ModelFileError, match="157 values; lsd/MultiRobot3-v1 gives 141"):
                check_model_dir(shipped_model_dir(name), versioned_env(MODELS[name], version), seed=EVALUATION_SEED)
    # an experiment that would run one of them on v1 is listed as not yet and refused with the reason
    runs = (Run("round2", "lsd/MultiRobot3-v0", ("learned:0.5",), (50,), model="multirobot3_round2"),)
    monkeypatch.setitem(EXPERIMENTS, "refused-on-v1", Experiment("refused-on-v1", "Fig. 0", "test", runs))
    assert main(["experiment", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    after = lines[[i for i, line in enumerate(lines) if line.startswith("refused-on-v1")][0] + 1]
    assert "--env-version v1: not yet: models refused: multirobot3_round2 takes 157 conditioning values" in after
    assert "no v1 version" in after
    assert main(["experiment", "refused-on-v1", "--env-version", "v1", "--out", str(tmp_path / "o"),
                 "--quick", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--env-version: expected models that can sample for the v1 envs" in err and "157 values" in err
    assert not (tmp_path / "o" / "results.csv").exists()

"""The RL arm of ``lsd experiment``: rollout rows beside the planner rows, the three-way table, ``--rl-only``."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from lsd.cli import main
from lsd.experiments import Experiment, Run, run_experiment
from lsd.experiments.base import EVALUATION_SEED, for_version
from lsd.experiments.rl_arm import RL_CONTROLLERS, rl_arm_rows, rl_policy_name, rl_run_names, three_way_table
from lsd.rl.controllers import make_controller
from lsd.rl.evaluation import check_policy_for_env, check_rl
from lsd.rl.policy import load_policy
from lsd.rl.rollout import rollout_row
from lsd.rl.shipped import shipped_policy_dir
from planners.errors import ModelFileError


def _experiment(env_id="lsd/Geometric2D-v0", problems=2):
    runs = (Run("a", env_id, ("uniform",), (50,), quick_budgets=(50, 100), quick_problems=problems),)
    return Experiment("t", "Fig. 0", "test", runs)


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_policies_are_found_by_problem_and_runs_are_named_by_env():
    assert rl_policy_name("lsd/Geometric2D-v0") == rl_policy_name("lsd/Geometric2D-v1") == "geometric2d"
    assert rl_policy_name("lsd/NarrowPassage-v1") == "narrow_passage"
    assert rl_policy_name("lsd/MazeLow-v1") == "maze_low" and rl_policy_name("lsd/Chain8-v1") == "chain8"
    assert rl_policy_name("lsd/Geometric3D-v0") is None and rl_policy_name("lsd/MazeHigh-v0") is None  # none shipped
    assert rl_run_names(["lsd/Geometric2D-v0", "lsd/Geometric2D-v0", "lsd/Geometric3D-v0"]) == {"rl": "lsd/Geometric2D-v0"}
    assert rl_run_names(["lsd/Geometric2D-v0", "lsd/NarrowPassage-v0"]) == {
        "rl-Geometric2D-v0": "lsd/Geometric2D-v0", "rl-NarrowPassage-v0": "lsd/NarrowPassage-v0"}
    assert rl_run_names(["lsd/MazeHigh-v0"]) == {}


def test_a_v0_policy_acts_on_v1_where_its_observation_matches_and_is_refused_elsewhere():
    policy = load_policy(shipped_policy_dir("geometric2d"))
    check_policy_for_env(policy, "lsd/Geometric2D-v1")  # same entries, same sizes
    assert check_rl([str(shipped_policy_dir("geometric2d"))], "lsd/Geometric2D-v1") == ["rl:sac"]
    with pytest.raises(ModelFileError, match="not for lsd/NarrowGap2D-v0"):
        check_policy_for_env(policy, "lsd/NarrowGap2D-v0")
    config = {**policy.config, "obs_sizes": {**policy.obs_sizes, "rays": 32}}
    wide = np.zeros((policy.layers[0][0].shape[0], policy.layers[0][0].shape[1] + 16))
    weights = {"layers.0.weight": wide, "layers.0.bias": policy.layers[0][1],
               "layers.1.weight": policy.layers[1][0], "layers.1.bias": policy.layers[1][1],
               "head.weight": policy.head[0], "head.bias": policy.head[1]}
    other = type(policy)(weights, config)
    with pytest.raises(ModelFileError, match=r"other sizes on lsd/Geometric2D-v1.*'rays': \(32, 16\)"):
        check_policy_for_env(other, "lsd/Geometric2D-v1")


def test_rl_rows_are_normalized_by_the_planners_reference():
    planner = [{"problem": 0, "success": True, "cost": 2.0, "normalized_cost": 2.0, "reference": "best"},  # best 1.0
               {"problem": 0, "success": True, "cost": 1.8, "normalized_cost": 1.2, "reference": "best"},  # best 1.5
               {"problem": 1, "success": False, "cost": math.nan, "normalized_cost": math.nan, "reference": "best"}]
    rows = rl_arm_rows("lsd/Geometric2D-v0", 2, planner, first_seed=EVALUATION_SEED)
    assert [r["sampler"] for r in rows] == ["rl:sac", *RL_CONTROLLERS] * 2
    for r in rows:
        actor = load_policy(shipped_policy_dir("geometric2d")) if r["sampler"] == "rl:sac" else make_controller(
            r["sampler"])
        again = rollout_row(actor, "lsd/Geometric2D-v0", seed=r["seed"], index=r["problem"])
        assert again["success"] == r["success"] and (not r["success"] or again["cost"] == r["cost"])
        if not r["success"]:
            assert math.isnan(r["normalized_cost"])
        elif r["problem"] == 0:
            assert r["normalized_cost"] == pytest.approx(r["cost"] / 1.0)  # the smallest reference over runs
        else:
            assert r["normalized_cost"] == 1.0  # no planner solved it: RL's own cost is the best found
        assert r["reference"] == "best"


@pytest.mark.slow
def test_an_experiment_adds_the_rl_arm_and_rl_only_keeps_the_planner_rows_byte_for_byte(tmp_path):
    out = tmp_path / "geo"
    report = run_experiment(_experiment(), out, quick=True, progress=False)
    assert {r["sampler"] for r in report["rows"]["rl"]} == {"rl:sac", "controller:straight"}
    rows = _rows(out / "results.csv")
    rl = [r for r in rows if r["run"] == "rl"]
    assert len(rl) == 2 * 2 and {r["n_samples"] for r in rl} == {"0"} and {r["planner"] for r in rl} == {"rl"}
    assert {r["seed"] for r in rl} == {r["seed"] for r in rows if r["run"] == "a"}  # the same problems
    claims = (out / "claims.md").read_text()
    table = claims.split("Three-way table, lsd/Geometric2D-v0 (2 held-out problems")[1].split("\n\n")[1]
    assert "| FMT\\* uniform | 100 |" in table and "| rl:sac (rollout) | — |" in table
    assert "| controller:straight (rollout) | — |" in table and "| FMT\\* uniform | 50 |" not in table
    assert "lsd experiment t --rl-only --out" in claims and "sha256 93fd06c4231e16b9" in claims

    # --rl-only: the planner lines as they were (the RL lines dropped first, as a pre-RL results.csv has none)
    data = (out / "results.csv").read_bytes()
    planner_only = b"".join(line for line in data.splitlines(keepends=True) if not line.rstrip().endswith(b",rl"))
    (out / "results.csv").write_bytes(planner_only)
    run_experiment(_experiment(), out, quick=True, progress=False, rl_only=True)
    merged = (out / "results.csv").read_bytes()
    assert merged.startswith(planner_only)
    rerun = [r for r in _rows(out / "results.csv") if r["run"] == "rl"]
    assert [{**r, "time_s": ""} for r in rerun] == [{**r, "time_s": ""} for r in rl]  # deterministic rollouts
    run_experiment(_experiment(), out, quick=True, progress=False, rl_only=True)  # replaced, not added twice
    assert len(_rows(out / "results.csv")) == len(rows)
    # RL rows under a name the experiment no longer gives its RL run (renamed since) are replaced too
    renamed = (out / "results.csv").read_bytes().replace(b",rl\n", b",rl-Old\n").replace(b",rl\r\n", b",rl-Old\r\n")
    assert renamed.count(b"rl-Old") == 4
    (out / "results.csv").write_bytes(renamed)
    run_experiment(_experiment(), out, quick=True, progress=False, rl_only=True)
    after = _rows(out / "results.csv")
    assert len(after) == len(rows) and not [r for r in after if r["run"] == "rl-Old"]
    assert (out / "results.csv").read_bytes().startswith(planner_only)
    assert "The RL rows were added" in (out / "claims.md").read_text()
    again = run_experiment(_experiment(), out, quick=True, progress=False, claims_only=True)  # read back
    assert len(again["rows"]["rl"]) == 4


@pytest.mark.slow
def test_the_rl_arm_runs_on_v1_and_at_the_command_line(tmp_path, capsys):
    out = tmp_path / "v1"
    report = run_experiment(for_version(_experiment(problems=1), "v1"), out, quick=True, progress=False)
    assert {r["seed"] for r in report["rows"]["rl"]} == {EVALUATION_SEED}
    assert "Three-way table, lsd/Geometric2D-v1" in (out / "claims.md").read_text()
    assert main(["experiment", "geometric", "--rl-only", "--out", str(tmp_path / "none")]) == 2  # no results.csv
    assert "results.csv" in capsys.readouterr().err


def test_the_three_way_table_names_the_run_where_runs_share_a_sampler():
    def row(problem, sampler, cost, planner="fmt", n=200):
        return {"problem": problem, "sampler": sampler, "n_samples": n, "success": True, "normalized_cost": cost,
                "time_s": 0.01, "planner": planner}

    env = "lsd/MazeLow-v0"
    rows = {"low-from-low": [row(0, "learned:0.5", 1.0)], "low-from-high": [row(0, "learned:0.5", 1.2)],
            "low-uniform": [row(0, "uniform", 1.1)], "rl": [row(0, "rl:sac", 1.5, "rl", 0)]}
    table = three_way_table({"low-from-low": env, "low-from-high": env, "low-uniform": env}, {"rl": env}, rows)
    lines = [ln for ln in table.splitlines() if ln.startswith("| FMT")]
    assert lines == ["| FMT\\* learned:0.5 (run low-from-low) | 200 | 100% (1/1) | 1.000 | 0.0100 |",
                     "| FMT\\* learned:0.5 (run low-from-high) | 200 | 100% (1/1) | 1.200 | 0.0100 |",
                     "| FMT\\* uniform | 200 | 100% (1/1) | 1.100 | 0.0100 |"]

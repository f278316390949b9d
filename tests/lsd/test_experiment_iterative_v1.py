"""The MultiRobot3-v1 models (rounds 0-1 of bootstrapped retraining) and the v1 iterative-retraining experiment
that runs them (issues #23, #24)."""

from __future__ import annotations

import csv
import hashlib
import json

import pytest

from lsd.cli import main
from lsd.experiments.base import EVALUATION_SEED, for_version, run_experiment
from lsd.experiments.multirobot import (
    ITERATIVE_RETRAINING,
    ROUND_MODELS,
    ROUND_MODELS_BY_VERSION,
    ROUNDS,
    ROUNDS_BY_VERSION,
    V1_PROBLEMS,
)
from lsd.shipped import EXPERIMENT_MODELS, REFUSED_ON, SHIPPED, shipped_model_dir
from wrappers.samplers import check_model_dir

VALIDATION_SEED = 50_000
V1_MODELS = ("multirobot3_round0_v1", "multirobot3_round1_v1")


def test_the_v1_experiment_runs_rounds_0_and_1_with_the_v1_models_and_v0_keeps_its_four_rounds():
    v1 = for_version(ITERATIVE_RETRAINING, "v1")
    assert [r.name for r in v1.runs] == ["uniform", "uniform-5000", "round0", "round1"]
    assert [r.model for r in v1.runs] == [None, None, *V1_MODELS]
    assert {r.env_id for r in v1.runs} == {"lsd/MultiRobot3-v1"} and {r.problems for r in v1.runs} == {V1_PROBLEMS}
    assert v1.cost_groups == (("uniform", "uniform-5000", "round0", "round1"),)
    assert "section 26" in " ".join(v1.notes) and v1.notes != ITERATIVE_RETRAINING.notes
    assert ROUNDS_BY_VERSION == {"v0": ROUNDS, "v1": ROUNDS[:2]} and ROUND_MODELS_BY_VERSION["v1"] == V1_MODELS
    v0 = for_version(ITERATIVE_RETRAINING, "v0")
    assert v0 is ITERATIVE_RETRAINING
    assert [r.name for r in v0.runs] == ["uniform", "uniform-5000", *ROUNDS]
    assert [r.model for r in v0.runs] == [None, None, *ROUND_MODELS] and {r.problems for r in v0.runs} == {100}
    assert {r.env_id for r in v0.runs} == {"lsd/MultiRobot3-v0"}


def test_the_v1_models_are_registered_and_only_rounds_without_a_v1_version_stay_refused(capsys):
    for name in (*V1_MODELS, "multirobot3_v1"):
        assert EXPERIMENT_MODELS[name] == "lsd/MultiRobot3-v1" and name not in SHIPPED
    # multirobot3_v1 is the round chosen on validation seeds: round 1
    chosen, round1 = shipped_model_dir("multirobot3_v1"), shipped_model_dir("multirobot3_round1_v1")
    for file in ("model.safetensors", "config.json", "training.json", "data_manifest.json"):
        assert (chosen / file).read_bytes() == (round1 / file).read_bytes()
    assert set(REFUSED_ON["v1"]) == {"multirobot3_round2", "multirobot3_round3"}
    assert main(["experiment", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    after = lines[[i for i, line in enumerate(lines) if line.startswith("iterative-retraining")][0] + 1]
    assert "--env-version v1: ids registered" in after


def _manifest_seeds(manifest):
    return range(manifest["seeds"]["first"], manifest["seeds"]["first"] + manifest["seeds"]["count"])


def test_the_v1_rounds_sample_for_v1_from_training_seeds_and_round_1_learned_from_round_0s_mixture_too():
    r0, r1 = (shipped_model_dir(name) for name in V1_MODELS)
    for folder in (r0, r1):
        meta = check_model_dir(folder, "lsd/MultiRobot3-v1", seed=EVALUATION_SEED)
        assert meta["env_id"] == "lsd/MultiRobot3-v1"
    # round 0: 2000 non-trivial problems (seeds 0..1999), uniform FMT*
    first = json.loads((r0 / "data_manifest.json").read_text())
    config = json.loads((r0 / "config.json").read_text())
    assert config["data_manifest_hash"] == first["dataset_sha256"] and first["complete"]
    assert first["settings"]["env_id"] == "lsd/MultiRobot3-v1" and "sampler" not in first["settings"]
    assert list(_manifest_seeds(first)) == list(range(2000)) and first["trivial_share"] == 0
    # round 1: the union of round 0's data and demonstrations planned with round 0's learned:0.5 on its seeds
    union = json.loads((r1 / "data_manifest.json").read_text())
    config = json.loads((r1 / "config.json").read_text())
    hashes = [m["dataset_sha256"] for m in union["datasets"]]
    assert hashes[0] == first["dataset_sha256"] and len(hashes) == 2
    assert config["data_manifest_hash"] == union["data_manifest_hash"] == hashlib.sha256(
        "\n".join(hashes).encode()).hexdigest()
    second = union["datasets"][1]
    assert second["complete"] and second["settings"]["sampler"] == "learned:0.5"
    assert second["settings"]["model_sha256"] == hashlib.sha256((r0 / "model.safetensors").read_bytes()).hexdigest()
    assert set(_manifest_seeds(second)) <= set(_manifest_seeds(first))
    assert union["problems"] == first["seeds"]["count"] + second["seeds"]["count"]
    assert max(_manifest_seeds(first)) < VALIDATION_SEED


@pytest.mark.parametrize("name", [*V1_MODELS, "multirobot3_v1"])
def test_v1_round_held_out_reconstruction_is_within_1_5x_of_training(name):
    training = json.loads((shipped_model_dir(name) / "training.json").read_text())
    held_out, train = training["final"]["val_recon"], training["final_train"]["train_eval_recon"]
    assert 0 < train and held_out <= 1.5 * train


@pytest.mark.slow
def test_the_quick_v1_form_runs_two_rounds_and_its_claims_read_round_1(tmp_path):
    report = run_experiment(for_version(ITERATIVE_RETRAINING, "v1"), tmp_path / "out", quick=True, progress=False)
    with open(tmp_path / "out" / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["run"] for r in rows} - {"rl"} == {"uniform", "uniform-5000", "round0", "round1"}  # rl: the RL arm
    assert {int(r["seed"]) for r in rows} <= set(range(EVALUATION_SEED, EVALUATION_SEED + 2))
    text = " ".join(figure for _, figure, _ in report["claims"])
    assert "round1/learned:0.5" in text and "round3" not in text
    claims = (tmp_path / "out" / "claims.md").read_text()
    assert "--env lsd/MultiRobot3-v1" in claims and "model `multirobot3_round1_v1`" in claims
    assert (tmp_path / "out" / "learned_distributions.png").stat().st_size > 1000


def test_for_version_drops_the_runs_of_other_versions_and_takes_their_models_and_notes():
    from lsd.experiments import Experiment, Run

    runs = (Run("a", "lsd/Geometric2D-v0", ("uniform",), (50,)),
            Run("b", "lsd/Geometric2D-v0", ("learned:0.5",), (50,), model="geometric2d", versions=("v0",)),
            Run("c", "lsd/Geometric2D-v0", ("learned:0.5",), (50,), model="geometric2d",
                models_by_version={"v1": "narrow_passage"}))
    experiment = Experiment("t", "Fig. 0", "test", runs, notes=("v0 note",), cost_groups=(("a", "b", "c"),),
                            notes_by_version={"v1": ("v1 note",)})
    v1 = for_version(experiment, "v1")
    assert [(r.name, r.model) for r in v1.runs] == [("a", None), ("c", "narrow_passage")]
    assert v1.cost_groups == (("a", "c"),) and v1.notes == ("v1 note",)
    assert for_version(experiment, "v0") is experiment and [r.name for r in experiment.runs] == ["a", "b", "c"]
    # without an entry for the version, MODEL_version where it ships
    assert for_version(_alone(runs[1]), "v1").runs[0].model == "geometric2d_v1"


def _alone(run):
    from dataclasses import replace

    from lsd.experiments import Experiment
    return Experiment("t", "Fig. 0", "test", (replace(run, versions=None),))

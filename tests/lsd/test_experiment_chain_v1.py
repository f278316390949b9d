"""The chain experiment on v1 runs with the shipped Chain8-v1 model (issue #24), trained on non-trivial Chain8-v1
training problems only."""

from __future__ import annotations

import hashlib
import json

from lsd.experiments.base import EVALUATION_SEED, for_version
from lsd.experiments.chain import CHAIN
from lsd.shipped import EXPERIMENT_MODELS, MODELS, SHIPPED, shipped_model_dir
from wrappers.samplers import check_model_dir

#: the first validation seed: training data must stay below it
VALIDATION_SEED = 50_000


def test_the_chain_runs_with_chain8_on_v0_and_chain8_v1_on_v1():
    assert [r.model for r in CHAIN.runs] == ["chain8"]
    v1 = for_version(CHAIN, "v1")
    assert [r.model for r in v1.runs] == ["chain8_v1"] and [r.env_id for r in v1.runs] == ["lsd/Chain8-v1"]
    assert EXPERIMENT_MODELS["chain8_v1"] == "lsd/Chain8-v1" and "chain8_v1" not in SHIPPED
    assert MODELS["chain8"] == "lsd/Chain8-v0"


def test_chain8_v1_samples_for_chain8_v1_and_learned_from_training_seeds_only():
    folder = shipped_model_dir("chain8_v1")
    meta = check_model_dir(folder, "lsd/Chain8-v1", seed=EVALUATION_SEED)
    config = json.loads((folder / "config.json").read_text())
    assert meta["env_id"] == config["env_id"] == "lsd/Chain8-v1"
    union = json.loads((folder / "data_manifest.json").read_text())
    manifests = union["datasets"]
    hashes = [m["dataset_sha256"] for m in manifests]
    # the union's identity as lsd train records it: the sha256 of its datasets' hashes, one per line, in order
    assert config["data_manifest_hash"] == union["data_manifest_hash"] == hashlib.sha256(
        "\n".join(hashes).encode()).hexdigest()
    seeds = []
    for m in manifests:
        assert m["complete"] and m["settings"]["env_id"] == "lsd/Chain8-v1" and m["trivial_share"] == 0
        seeds += range(m["seeds"]["first"], m["seeds"]["first"] + m["seeds"]["count"])
    assert len(set(seeds)) == len(seeds) == union["problems"] >= 5000 and max(seeds) < VALIDATION_SEED


def test_chain8_v1_records_its_training_and_held_out_reconstruction_and_its_early_stopping():
    training = json.loads((shipped_model_dir("chain8_v1") / "training.json").read_text())
    held_out, train = training["final"]["val_recon"], training["final_train"]["train_eval_recon"]
    assert 0 < train < held_out < 1.5 * train  # on whole held-out problems: within the 1.5x (RESULTS 34)
    assert training["val_split"] == "problem" and training["early_stopping"]["best_step"] > 0
    # the cubes as a set (--condition boxes: 30 slots of [lo (3), hi (3), mask]), not the 11^3 grid
    assert training["config"]["set_shape"] == [30, 7] and training["config"]["grid_shape"] is None
    assert training["config"]["early_stopping"] == 2

"""The shipped Geometric3D-v1 model (issue #24): registered, trained on >= 5000 non-trivial problems, samples near plans."""

import json

import numpy as np

from lsd.sampling import sampler_for_env
from lsd.shipped import EXPERIMENT_MODELS, SHIPPED, shipped_model_dir
from lsd_envs.registration import make_env
from planners.registry import planner_class
from wrappers.samplers import check_model_dir

ENV = "lsd/Geometric3D-v1"


def test_geometric3d_v1_is_registered_and_its_data_are_5000_nontrivial_training_problems():
    assert EXPERIMENT_MODELS["geometric3d_v1"] == ENV and "geometric3d_v1" not in SHIPPED
    folder = shipped_model_dir("geometric3d_v1")
    manifest = json.loads((folder / "data_manifest.json").read_text())
    counts, settings = manifest["counts"], manifest["settings"]
    assert settings["env_id"] == ENV and settings["first_seed"] == 0 and settings["first_seed"] + settings["n_problems"] <= 50000
    assert counts["solved"] >= 5000 and counts["trivial"] == 0 and manifest["complete"]
    config = json.loads((folder / "config.json").read_text())
    assert config["data_manifest_hash"] == manifest["dataset_sha256"]
    assert config["architecture"]["set_shape"] is not None  # it conditions on the cubes as a set (--condition boxes)
    training = json.loads((folder / "training.json").read_text())
    assert training["val_split"] == "problem" and training["held_out_rows"] > 0
    check_model_dir(folder, ENV, {}, 50000)  # the conditioning fits the env's


def to_path(x: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Each point's distance to the polyline ``path``."""
    a, d = path[:-1], np.diff(path, axis=0)
    t = np.clip(np.einsum("nsk,sk->ns", x[:, None] - a, d) / np.einsum("sk,sk->s", d, d), 0, 1)
    return np.linalg.norm(x[:, None] - (a + t[..., None] * d), axis=2).min(axis=1)


def test_geometric3d_v1_samples_gather_near_plans_of_validation_problems():
    env, ratios = make_env(ENV), []
    for seed in (50000, 50001, 50002):
        env.reset(seed=seed)
        problem = env.unwrapped.problem
        learned = sampler_for_env("learned:1", env, seed=0, model=str(shipped_model_dir("geometric3d_v1"))).sample(2000)
        assert learned.shape == (2000, 3) and problem.is_valid(learned).all()
        uniform = np.random.default_rng(0).uniform(problem.space.low, problem.space.high, size=(2000, 3))
        path = planner_class("fmt")(problem, seed=1).solve(n_samples=2000).path  # a uniform FMT* plan
        ratios.append(np.median(to_path(learned, path)) / np.median(to_path(uniform, path)))
    assert np.mean(ratios) < 0.75  # nearer a plan than uniform draws, on problems it was not trained on

"""The shipped -v1 maze models (issue #24): registered for the v1 mazes, trained on non-trivial training problems of
their own complexity (the mixed one on all three), used by the v1 maze experiment, and sampling near plans."""

import json

import numpy as np

from lsd.experiments.base import EVALUATION_SEED, for_version
from lsd.experiments.maze import MAZE_GENERALIZATION, TEST, TRAIN
from lsd.sampling import sampler_for_env
from lsd.shipped import EXPERIMENT_MODELS, SHIPPED, shipped_model_dir
from lsd_envs.registration import make_env
from planners.registry import planner_class
from wrappers.samplers import check_model_dir

V1_MODELS = {f"{model}_v1": complexity for complexity, (model, _) in TRAIN.items()}
V1_TESTS = tuple(env_id.replace("-v0", "-v1") for env_id in TEST.values())


def test_the_v1_maze_models_are_registered_and_learned_from_nontrivial_training_problems():
    for name, complexity in V1_MODELS.items():
        env_id = f"lsd/Maze{complexity.capitalize()}-v1"
        assert EXPERIMENT_MODELS[name] == env_id and name not in SHIPPED
        folder = shipped_model_dir(name)
        config = json.loads((folder / "config.json").read_text())
        union = json.loads((folder / "data_manifest.json").read_text())
        assert union["format"] == "lsd-demonstrations-union" and config["env_id"] == env_id
        assert config["data_manifest_hash"] == union["data_manifest_hash"]
        envs = set()
        for manifest in union["datasets"]:
            settings, counts = manifest["settings"], manifest["counts"]
            assert manifest["complete"] and counts["trivial"] == 0 and counts["solved"] > 0.9 * settings["n_problems"]
            assert settings["first_seed"] + settings["n_problems"] <= 50000  # training seeds: no validation, no held-out
            envs.add(settings["env_id"])
        # one complexity's data, or (mixed, the paper's "All") the three complexities' data
        assert envs == ({env_id} if complexity != "mixed" else set(V1_TESTS))
        assert union["problems"] == sum(m["counts"]["problems_total"] for m in union["datasets"]) >= 2000
        for test in V1_TESTS:  # one env family: every model samples for every complexity
            assert check_model_dir(folder, test, {}, EVALUATION_SEED)["env_id"] == env_id


def test_the_v1_maze_experiment_runs_the_v1_models():
    runs = for_version(MAZE_GENERALIZATION, "v1").runs
    models = {run.model for run in runs if run.model is not None}
    assert models == set(V1_MODELS)
    assert {run.env_id for run in runs} == set(V1_TESTS)


def _to_path(x: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Each point's distance to the polyline ``path`` (positions only)."""
    a, d = path[:-1], np.diff(path, axis=0)
    t = np.clip(np.einsum("nsk,sk->ns", x[:, None] - a, d) / np.einsum("sk,sk->s", d, d), 0, 1)
    return np.linalg.norm(x[:, None] - (a + t[..., None] * d), axis=2).min(axis=1)


def test_maze_high_v1_samples_gather_near_plans_of_validation_problems():
    env, ratios = make_env("lsd/MazeHigh-v1"), []
    for seed in (50000, 50001, 50002):
        env.reset(seed=seed)
        problem = env.unwrapped.problem
        learned = sampler_for_env("learned:1", env, seed=0, model=str(shipped_model_dir("maze_high_v1"))).sample(1000)
        assert learned.shape == (1000, 4)
        result = planner_class("fmt")(problem, seed=1).solve(n_samples=2000)  # a uniform FMT* plan
        assert result.success
        path = np.asarray(result.path)[:, :2]
        uniform = np.random.default_rng(0).uniform(problem.space.low, problem.space.high, size=(1000, 4))
        ratios.append(np.median(_to_path(learned[:, :2], path)) / np.median(_to_path(uniform[:, :2], path)))
    assert np.mean(ratios) < 0.75  # nearer a plan than uniform draws, on problems it was not trained on

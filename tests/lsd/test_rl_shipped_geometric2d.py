"""The shipped Geometric2D policy: it loads with its recorded observation wrappers, its weights are the ones its
config names, and its rollouts on validation problems reach the goal on paths that a 20x finer check passes."""

import hashlib
import json
import warnings

import numpy as np
import pytest

pytest.importorskip("safetensors")

from lsd.rl.policy import load_policy  # noqa: E402
from lsd.rl.rollout import rollout  # noqa: E402
from lsd.rl.shipped import shipped_policy_dir  # noqa: E402

warnings.filterwarnings("ignore", message=".*out of date.*")
ENV = "lsd/Geometric2D-v0"
SEEDS = range(50_000, 50_020)  # validation seeds (never the held-out 100000+)


def _finely_free(path: np.ndarray, lo: np.ndarray, hi: np.ndarray, per_step: int = 20) -> bool:
    """Every point at 1/per_step of each step is inside [0, 1]^2 and outside every closed box (no slab test)."""
    t = np.linspace(0.0, 1.0, per_step + 1)[None, :, None]
    pts = (path[:-1, None] + t * (path[1:, None] - path[:-1, None])).reshape(-1, 2)
    inside = np.all((pts[:, None] >= lo[None]) & (pts[:, None] <= hi[None]), axis=2).any(axis=1)
    return bool(np.all((pts >= 0) & (pts <= 1)) and not inside.any())


@pytest.fixture(scope="module")
def shipped():
    folder = shipped_policy_dir("geometric2d")
    if folder is None:
        pytest.skip("no shipped geometric2d policy")
    return folder


def test_the_config_names_its_weights_and_the_policy_observes_what_it_was_trained_on(shipped):
    config = json.loads((shipped / "config.json").read_text())
    digest = hashlib.sha256((shipped / config["tensors"]["file"]).read_bytes()).hexdigest()
    assert digest == config["tensors"]["sha256"]
    assert config["env_id"] == ENV and config["steps"] > 0 and config["wall_time_s"] > 0
    assert 0 < config["validation"]["success_rate"] <= 1
    policy = load_policy(shipped)
    env = policy.make_env(ENV)
    obs, _ = env.reset(seed=SEEDS[0])
    assert sorted(obs) == sorted(policy.obs_keys)


def test_rollouts_reach_the_goal_on_paths_a_finer_check_passes(shipped):
    policy = load_policy(shipped)
    env = policy.make_env(ENV)
    solved = 0
    for seed in SEEDS:
        result = rollout(policy, env, seed=seed)
        problem = env.unwrapped.problem
        if not result.success:
            continue
        solved += 1
        path = result.path
        assert _finely_free(path, problem.boxes.lo, problem.boxes.hi), seed
        assert np.linalg.norm(path[-1] - problem.goal.center) <= problem.goal.radius, seed
        assert result.cost == pytest.approx(float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()))
    assert solved >= len(SEEDS) // 2  # it validated at 0.64 on seeds 50000-50049

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lsd_envs  # noqa: F401
from planners.errors import InvalidInput, ModelFileError
from wrappers.learned_sampling import LearnedSampling
from wrappers.learning.cvae import CVAE
from wrappers.learning.model_io import save_model
from wrappers.planning_stats import PlanningStats
from wrappers.run_planner import plan


def tiny_model(x_dim=2, y_dim=125, seed=0):
    """An untrained CVAE normalised on real conditions, so its draws land near the unit square."""
    import torch

    torch.manual_seed(seed)
    m = CVAE(x_dim=x_dim, y_dim=y_dim, latent_dim=2, hidden=(8,))
    env = gym.make("lsd/Geometric2D-v0")
    ys = []
    for s in range(30):
        env.reset(seed=s)
        ys.append(env.unwrapped.conditioning_vector())
    y = np.array(ys)[:, :y_dim] if y_dim <= 125 else np.random.default_rng(seed).random((30, y_dim))
    m.fit_normalization(0.2 + 0.6 * np.random.default_rng(seed).random((30, x_dim)), y)
    return m


class SpreadModel:
    """Stands in for a trained CVAE (same protocol): draws spread around a point of the unit square."""

    x_dim, y_dim = 2, 125

    def sample_numpy(self, y, n=None, rng=None):
        return np.clip(0.5 + 0.3 * np.random.default_rng(rng.integers(1 << 30)).normal(size=(n, 2)), -0.1, 1.1)


def test_learned_sampling_passes_check_env_and_gives_a_mixture():
    env = LearnedSampling(gym.make("lsd/Geometric2D-v0"), SpreadModel(), lam=0.5)
    check_env(env, skip_render_check=True)
    env.reset(seed=3)
    s = env.get_wrapper_attr("sampler")(seed=1)
    x = s.sample(101)
    assert x.shape == (101, 2) and s.last_counts == (50, 51)
    assert env.unwrapped.problem.is_valid(x).all()


def test_learned_sampling_type_checks():
    with pytest.raises(ModelFileError, match="125"):
        LearnedSampling(gym.make("lsd/Geometric2D-v0"), tiny_model(y_dim=7)).reset(seed=0)
    with pytest.raises(InvalidInput, match="lsd planning env"):
        LearnedSampling(gym.make("CartPole-v1"), tiny_model())
    with pytest.raises(InvalidInput, match="lam"):
        LearnedSampling(gym.make("lsd/Geometric2D-v0"), tiny_model(), lam=1.5)


def test_model_directory_for_another_env_is_refused(tmp_path):
    save_model(tiny_model(), tmp_path / "m", {"env_id": "lsd/Geometric3D-v0"})
    with pytest.raises(ModelFileError, match="Geometric3D"):
        LearnedSampling(gym.make("lsd/Geometric2D-v0"), str(tmp_path / "m"))


def test_a_maze_model_samples_on_every_maze_complexity_and_nowhere_else(tmp_path):
    """The maze family (lsd_envs.registration.ENV_FAMILIES): one state space and conditioning layout."""
    import torch

    torch.manual_seed(0)
    model = CVAE(x_dim=4, y_dim=129, latent_dim=2, hidden=(8,))
    env = gym.make("lsd/MazeLow-v0")
    ys = np.array([(env.reset(seed=s), env.unwrapped.conditioning_vector())[1] for s in range(20)])
    model.fit_normalization(np.random.default_rng(0).random((20, 4)), ys)
    save_model(model, tmp_path / "m", {"env_id": "lsd/MazeLow-v0"})
    for env_id in ("lsd/MazeLow-v0", "lsd/MazeMedium-v0", "lsd/MazeHigh-v0", "lsd/MazeMixed-v0"):
        wrapped = LearnedSampling(gym.make(env_id), str(tmp_path / "m"))
        wrapped.reset(seed=100_000)
        assert wrapped.get_wrapper_attr("sampler")(seed=0).sample(20).shape == (20, 4)
    with pytest.raises(ModelFileError, match="a model for lsd/MazeLow-v0, not for lsd/NarrowPassage-v0 "
                                             r"\(it carries over to its family only: lsd/MazeLow-v0, "):
        LearnedSampling(gym.make("lsd/NarrowPassage-v0"), str(tmp_path / "m"))


def test_planning_stats_records_planners_and_rl():
    env = PlanningStats(LearnedSampling(gym.make("lsd/Geometric2D-v0"), SpreadModel()))
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    learned = plan(env, "fmt", n_samples=400, seed=0)
    from planners.samplers import UniformSampler

    uniform = plan(env, "prm", n_samples=400, sampler=UniformSampler(env.unwrapped.problem, rng=0))
    recs = env.get_wrapper_attr("planning_records")
    assert [r["source"] for r in recs[-2:]] == ["fmt:learned:0.5", "prm:UniformSampler"]
    assert recs[-2]["cost"] == learned.cost and recs[-1]["n_samples"] == uniform.n_samples == 400
    # an RL episode driving straight to the goal of a simple problem
    from lsd_envs.worlds import random_box_world

    spec = random_box_world(2, 0)
    spec.boxes[:] = [[0.0, 0.0], [0.01, 0.01]]
    spec.start, spec.goal = np.array([0.2, 0.5]), np.array([0.5, 0.5])
    env.reset(options={"problem": spec})
    for _ in range(10):
        _, _, term, trunc, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        if term:
            break
    rec = info["planning_stats"]
    assert rec["source"] == "rl" and rec["success"] and rec["steps"] in (5, 6)
    assert rec["cost"] == pytest.approx(0.05 * rec["steps"], abs=1e-9)

import gymnasium as gym
import numpy as np
import pytest

import lsd_envs  # noqa: F401
from lsd_envs.envs.geometric import GeometricEnv
from lsd_envs.worlds import problem_to_dict, random_box_world
from planners.errors import InvalidInput


def test_reset_matches_the_generator_with_the_same_seed():
    env = gym.make("lsd/Geometric3D-v0")
    env.reset(seed=11)
    spec = random_box_world(3, np.random.default_rng(11))
    assert np.array_equal(env.unwrapped.world.boxes, spec.boxes)


def test_problem_distribution_documented():
    for seed in range(30):
        spec = random_box_world(2, seed)
        sides = spec.boxes[:, 1] - spec.boxes[:, 0]
        assert np.allclose(sides[:, 0], sides[:, 1])  # cubes
        assert np.all((sides >= 0.1) & (sides <= 0.25))
        assert np.all(spec.boxes >= 0) and np.all(spec.boxes <= 1)
        assert np.linalg.norm(spec.start - spec.goal) >= 0.5
        p = spec.to_problem()
        assert p.is_valid(np.stack([spec.start, spec.goal])).all()


def test_dim_argument_and_obs_layout():
    env = GeometricEnv(dim=4)
    obs, _ = env.reset(seed=0)
    assert obs["occupancy"].shape == (11**4,)
    grid = env.problem.conditioning["occupancy"]
    assert np.array_equal(grid.ravel(), obs["occupancy"])
    assert env.conditioning_vector().shape == (4 + 4 + 11**4,)


def test_step_moves_and_reward_is_path_length():
    env = GeometricEnv(dim=2)
    spec = random_box_world(2, 0)
    spec.boxes = spec.boxes * 0 + np.array([[0.0, 0.0], [0.01, 0.01]])  # tiny corner boxes
    spec.start = np.array([0.5, 0.5])
    spec.goal = np.array([0.9, 0.5])
    obs, _ = env.reset(options={"problem": problem_to_dict(spec)})
    obs, reward, term, trunc, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert np.allclose(obs["observation"], [0.55, 0.5])
    assert reward == pytest.approx(-0.05) and not term and not info["collision"]


def test_collision_terminates_and_reaching_goal_succeeds():
    env = GeometricEnv(dim=2)
    spec = random_box_world(2, 0)
    spec.boxes[:] = np.array([[0.56, 0.0], [0.6, 0.4]])
    spec.start = np.array([0.55, 0.2])
    spec.goal = np.array([0.9, 0.9])
    env.reset(options={"problem": spec})
    _, reward, term, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert term and info["collision"] and reward == pytest.approx(-0.05 - 1.0)
    assert np.allclose(env.state, [0.55, 0.2])  # stayed put
    spec.start = np.array([0.9, 0.82])
    env.reset(options={"problem": spec})
    _, reward, term, _, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
    assert term and info["is_success"] and reward == pytest.approx(-0.05 + 1.0)


def test_compute_reward_is_vectorized_for_her():
    env = GeometricEnv(dim=2)
    env.reset(seed=0)
    ag = np.array([[0.5, 0.5], [0.9, 0.9]])
    dg = np.array([[0.5, 0.52], [0.1, 0.1]])
    infos = [{"step_length": 0.05, "collision": False}, {"step_length": 0.02, "collision": True}]
    r = env.compute_reward(ag, dg, infos)
    assert r.shape == (2,) and r[0] == pytest.approx(-0.05 + 1) and r[1] == pytest.approx(-0.02 - 1)


@pytest.mark.parametrize("action", [np.array([2.0, 0.0]), np.array([np.nan, 0.0]), np.zeros(3)])
def test_bad_actions_raise(action):
    env = GeometricEnv(dim=2)
    env.reset(seed=0)
    with pytest.raises(InvalidInput, match="action"):
        env.step(action)


def test_bad_arguments():
    with pytest.raises(InvalidInput, match="dim"):
        GeometricEnv(dim=1)
    with pytest.raises(InvalidInput, match="render_mode"):
        GeometricEnv(render_mode="human")
    env = GeometricEnv(dim=2)
    with pytest.raises(InvalidInput, match="options"):
        env.reset(options={"seed": 1})

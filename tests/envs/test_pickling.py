"""Every registered env pickles after ``reset``, and vector envs in subprocesses can send its problem back."""

import pickle

import gymnasium as gym
import numpy as np
import pytest

import lsd_envs  # noqa: F401
from lsd_envs.registration import ENVS

IDS = sorted(ENVS)


def make(env_id: str) -> gym.Env:
    """A module-level env factory: it pickles by reference, so a spawned worker imports this module (and lsd_envs)."""
    return gym.make(env_id)


def _problem_of(env_id: str, seed: int):
    env = gym.make(env_id)
    env.reset(seed=seed)
    return env.unwrapped.problem


def _same_problem(a, b) -> bool:
    return (np.array_equal(a.start, b.start) and np.array_equal(a.goal.center, b.goal.center)
            and all(np.array_equal(a.conditioning[k], b.conditioning[k]) for k in a.conditioning))


@pytest.mark.parametrize("env_id", IDS)
def test_env_pickles_after_reset_and_goes_on_the_same(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    again = pickle.loads(pickle.dumps(env))
    assert again.unwrapped.problem_dict() == env.unwrapped.problem_dict()
    action = np.full(env.action_space.shape, 0.5, dtype=np.float32)
    a, b = env.step(action), again.step(action)
    for key in a[0]:
        assert np.array_equal(a[0][key], b[0][key]), key
    assert a[1:4] == b[1:4]
    state = a[0]["observation"][: env.unwrapped.state_dim].astype(float)[None]   # the state leads `observation`
    assert np.array_equal(again.unwrapped.problem.check_motions(env.unwrapped.problem.start[None], state),
                          env.unwrapped.problem.check_motions(env.unwrapped.problem.start[None], state))
    # the generator state travelled too: the next drawn problem is the same
    assert again.reset()[0]["start"].tolist() == env.reset()[0]["start"].tolist()


@pytest.mark.parametrize("env_id", IDS)
def test_async_vector_env_get_attr_problem(env_id):
    envs = gym.vector.AsyncVectorEnv([lambda: make(env_id)] * 2, context="fork")
    try:
        envs.reset(seed=[0, 1])
        problems = envs.get_attr("problem")
    finally:
        envs.close()
    assert len(problems) == 2
    assert _same_problem(problems[0], _problem_of(env_id, 0)) and _same_problem(problems[1], _problem_of(env_id, 1))


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_subproc_vec_env_get_attr_problem(env_id):
    vec_env = pytest.importorskip("stable_baselines3.common.vec_env")
    envs = vec_env.SubprocVecEnv([lambda: make(env_id)] * 2, start_method="fork")
    try:
        envs.seed(0)
        envs.reset()
        problems = envs.get_attr("problem")
    finally:
        envs.close()
    assert len(problems) == 2
    assert _same_problem(problems[0], _problem_of(env_id, 0)) and _same_problem(problems[1], _problem_of(env_id, 1))


def test_spawned_workers():
    """Fresh interpreters (one id, ~5 s of imports): the factory travels by reference, the problem comes back."""
    env_id = "lsd/NarrowPassage-v0"
    envs = gym.vector.AsyncVectorEnv([lambda: make(env_id)] * 2, context="spawn")
    try:
        envs.reset(seed=[3, 4])
        problems = envs.get_attr("problem")
    finally:
        envs.close()
    assert _same_problem(problems[1], _problem_of(env_id, 4))

"""lsd/Chain8-v1: 20 to 30 cubes centred within the chain's reach, a goal ball of 0.1, non-trivial problems only.

Counts and placement are rechecked from the problem JSON with the geometry written here; the
direct connection is rechecked with the exact numpy validity of the true (unthickened) links at
configurations ten times closer than the world's motion check.
"""

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lsd_envs  # noqa: F401 (registers the ids)
from lsd_envs.kinematics import chain_validity_numpy
from lsd_envs.worlds.chain import ChainSpec
from lsd_envs.worlds.problem_io import planning_problem_from_dict
from planners.errors import InvalidInput

ID = "lsd/Chain8-v1"
SEEDS = range(12)
BASE = np.array([0.1, 0.5, 0.5])
REACH = 8 * 0.1  # eight links of 0.1


@pytest.fixture(scope="module")
def problems():
    env = gym.make(ID)
    out = []
    for seed in SEEDS:
        env.reset(seed=seed)
        out.append(env.unwrapped.problem_dict())
    return out


def test_gymnasium_and_sb3_checkers():
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is different from the unwrapped version.*")
        check_env(gym.make(ID))
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        warnings.filterwarnings("ignore", message=".*GoalEnv.*")
        sb3_checker.check_env(gym.make(ID), warn=True)


def test_cube_count_and_placement_within_reach(problems):
    counts = []
    for data in problems:
        boxes = np.array(data["boxes"], dtype=np.float64)
        counts.append(len(boxes))
        assert 20 <= len(boxes) <= 30
        sides = boxes[:, 1] - boxes[:, 0]
        assert np.allclose(sides, sides[:, :1]) and np.all((sides >= 0.1) & (sides <= 0.25)), "cubes of U[0.1, 0.25]"
        assert np.all(boxes >= 0.0) and np.all(boxes <= 1.0), "cubes inside the workspace"
        centres = boxes.mean(axis=1)
        assert np.all(np.linalg.norm(centres - BASE, axis=1) <= REACH), "every cube centred within the chain's reach"
        gap = np.maximum(np.maximum(boxes[:, 0] - BASE, BASE - boxes[:, 1]), 0.0)
        assert np.all(np.linalg.norm(gap, axis=1) > 0.1 + 0.02), "the base link is free at every q1"
        assert data["goal_radius"] == 0.1
    assert len(set(counts)) > 3, f"the count is drawn from 20..30, got {counts}"


def test_direct_line_collides_at_ten_times_finer_resolution(problems):
    for data in problems:
        spec = ChainSpec.from_dict(data)
        chain = spec.chain()
        a, b = spec.start, spec.goal
        step = spec.resolution / 10  # no link point moves farther between two checked configurations
        n = int(np.ceil(chain.displacement_bound((b - a)[None])[0] / step)) + 1
        q = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        world = (spec.link_radius, spec.workspace[0], spec.workspace[1], spec.boxes[:, 0], spec.boxes[:, 1])
        # checked from the start on, 256 configurations at a time: all() stops at the first collision
        free = (chain_validity_numpy(chain, q[i:i + 256], *world) for i in range(0, n, 256))
        assert chain_validity_numpy(chain, q[:1], *world)[0] and not all(ok.all() for ok in free), (
            "the straight joint-space line from start to goal must collide")
        assert np.linalg.norm(b - a) > spec.goal_radius


def test_json_round_trip_of_a_v1_problem(problems):
    env = gym.make(ID)
    for data in problems[:3]:
        text = json.dumps(data, allow_nan=False)
        obs, info = env.reset(options={"problem": json.loads(text)})
        assert env.unwrapped.problem_dict() == data and info["rejected_draws"] == 0
        assert env.observation_space.contains(obs)
        problem = planning_problem_from_dict(json.loads(text))
        assert np.array_equal(problem.start, np.array(data["start"]))
        assert np.array_equal(problem.goal.center, np.array(data["goal"]))


def test_obstacle_slots_pad_with_zeros(problems):
    env = gym.make(ID)
    for seed, data in zip(SEEDS, problems):
        obs, _ = env.reset(seed=seed)
        slots = obs["obstacles"].reshape(30, 2, 3)
        m = len(data["boxes"])
        assert np.allclose(slots[:m], np.array(data["boxes"], dtype=np.float32))
        assert np.all(slots[m:] == 0.0)
    assert env.unwrapped.conditioning_vector().shape == (1347,)


def test_box_counts_outside_the_range_are_refused(problems):
    v0 = gym.make("lsd/Chain8-v0")
    v0.reset(seed=0)
    with pytest.raises(InvalidInput, match="20 to 30 boxes"):
        gym.make(ID).reset(options={"problem": v0.unwrapped.problem_dict()})  # 10 cubes
    with pytest.raises(InvalidInput, match="10 boxes"):
        v0.reset(options={"problem": problems[0]})


@pytest.mark.parametrize(("kwargs", "field"), [({"box_reach": 0.1}, "box_reach"), ({"box_reach": float("nan")},
                                                "box_reach"), ({"n_obstacles": (30, 20)}, "n_obstacles"),
                                               ({"n_obstacles": (20, 30, 40)}, "n_obstacles"),
                                               ({"n_obstacles": (20, 10**9)}, "n_obstacles")])
def test_bad_v1_options_are_refused_by_name(kwargs, field):
    with pytest.raises(InvalidInput) as err:
        gym.make("lsd/Chain8-v0", **kwargs)
    assert err.value.field == field


def test_v0_draws_are_unchanged_by_the_new_options():
    plain = gym.make("lsd/Chain8-v0")
    explicit = gym.make("lsd/Chain8-v0", n_obstacles=10, box_reach=None)
    plain.reset(seed=5)
    explicit.reset(seed=5)
    assert plain.unwrapped.problem_dict() == explicit.unwrapped.problem_dict()

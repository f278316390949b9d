"""The RL-ready env options: reward_type, collision, goal, rays — every variant passes both checkers."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lsd_envs  # noqa: F401
from lsd_envs.registration import ENVS, unversioned
from planners.core.rays import ray_directions, ray_distances
from planners.errors import InvalidInput

IDS = sorted(ENVS)
DOUBLE_INTEGRATOR = [i for i in IDS if "Maze" in i or "NarrowPassage" in i]
VARIANTS = [
    {"reward_type": "sparse", "collision": "stay", "rays": True},
    {"reward_type": "dense", "rays": 8},
    {"collision": "stay"},
]


SIGNED_AXES = {"lsd/Chain8": 16, "lsd/MultiRobot3": 12}


def variants(env_id):
    extra = [{"goal": "position", "reward_type": "sparse", "collision": "stay", "rays": True}]
    name = unversioned(env_id)
    if name in SIGNED_AXES:  # rays in a joint space beyond 3-D: the 2·dim signed axes are the only count
        out = [{**v, "rays": SIGNED_AXES[name]} if v.get("rays") == 8 else v for v in VARIANTS]
    else:
        out = VARIANTS + (extra if env_id in DOUBLE_INTEGRATOR else [])
    # a later version draws its problems differently and shares the options' code with v0: its first variant
    # (every option at once but the goal mode) checks that the options hold on its problems
    return out if env_id.endswith("-v0") else out[:1]


CASES = [(i, kw) for i in IDS for kw in variants(i)]


@pytest.mark.parametrize("env_id, kwargs", CASES, ids=[f"{i}-{sorted(kw.items())}" for i, kw in CASES])
def test_both_checkers_pass_on_every_variant(env_id, kwargs):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id, **kwargs)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is different from the unwrapped version.*")
        check_env(env)
        check_env(env.unwrapped)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        warnings.filterwarnings("ignore", message=".*GoalEnv.*")
        sb3_checker.check_env(env, warn=True)


@pytest.mark.parametrize("env_id", IDS)
def test_defaults_keep_the_observation_keys(env_id):
    obs, info = gym.make(env_id).reset(seed=0)
    assert "rays" not in obs and "previous_achieved_goal" not in info
    base = gym.make(env_id).unwrapped
    assert (base.reward_type, base.collision, base.rays) == ("cost", "terminate", 0)


def _collide(env, seed=0, max_steps=400):
    """Push toward the lower bounds until a step collides; returns (state before, obs, terminated, info)."""
    env.reset(seed=seed)
    base = env.unwrapped
    action = -np.ones(env.action_space.shape, dtype=np.float32)
    for _ in range(max_steps):
        before = base.state.copy()
        obs, _, terminated, truncated, info = env.step(action)
        if info["collision"]:
            return before, obs, terminated, info
        if terminated or truncated:
            env.reset(seed=seed + 1000)
    raise AssertionError("no collision")


@pytest.mark.parametrize("env_id", IDS)
def test_stay_leaves_the_state_unchanged_and_goes_on(env_id):
    env = gym.make(env_id, collision="stay", max_episode_steps=1000)
    before, obs, terminated, info = _collide(env)
    base = env.unwrapped
    assert np.array_equal(base.state, before) and not terminated
    assert np.array_equal(obs["observation"][: base.state_dim], before.astype(np.float32))  # the state leads it
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))  # the episode goes on
    default = gym.make(env_id, max_episode_steps=1000)
    _, _, terminated, _ = _collide(default)
    assert terminated


@pytest.mark.parametrize("env_id", IDS)
def test_sparse_rewards(env_id):
    env = gym.make(env_id, reward_type="sparse", collision="stay")
    obs, _ = env.reset(seed=1)
    dg = obs["desired_goal"]
    far = env.observation_space["desired_goal"].low if not np.allclose(dg, 0) else env.observation_space["desired_goal"].high
    info = {"collision": False, "step_length": 0.1}
    assert env.compute_reward(dg, dg, info) == 0.0
    assert env.compute_reward(far, dg, info) == -1.0
    assert env.compute_reward(far, dg, {**info, "collision": True}) == -2.0
    batch = env.compute_reward(np.stack([dg, far]), np.stack([dg, dg]), np.array([info, info]))
    assert batch.tolist() == [0.0, -1.0]
    _, reward, terminated, _, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert reward == -1.0 and not info["is_success"] and not terminated


@pytest.mark.parametrize("env_id", ["lsd/Geometric2D-v0", "lsd/NarrowPassage-v0"])
def test_dense_reward_is_sparse_plus_a_telescoping_potential(env_id):
    env = gym.make(env_id, reward_type="dense", collision="stay")
    obs, _ = env.reset(seed=2)
    base = env.unwrapped
    first = obs["achieved_goal"].astype(np.float64)
    total, steps, rng = 0.0, 0, np.random.default_rng(0)
    for _ in range(30):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        sparse = -1.0 * (not info["is_success"]) - base.collision_penalty * info["collision"]
        total += reward - sparse
        steps += 1
        if terminated or truncated:
            break
    scale = base._potential_scale()
    goal = obs["desired_goal"].astype(np.float64)
    phi = lambda ag: -np.linalg.norm(ag.astype(np.float64) - goal) / scale
    assert total == pytest.approx(phi(obs["achieved_goal"]) - phi(first), abs=1e-6)


@pytest.mark.parametrize("env_id", DOUBLE_INTEGRATOR)
def test_position_goal(env_id):
    env = gym.make(env_id, goal="position")
    obs, _ = env.reset(seed=0)
    base = env.unwrapped
    k = base.position_dims
    assert obs["achieved_goal"].shape == obs["desired_goal"].shape == (k,)
    goal = base.problem.goal
    state = goal.center.copy()
    state[k:] = goal.center[k:] + 2 * goal.tolerance[k:]  # right place, wrong velocity
    assert base._success(state) and not goal.contains_state(state)
    default = gym.make(env_id)
    default.reset(seed=0)
    assert default.unwrapped._success(goal.center) and not default.unwrapped._success(state)
    with pytest.raises(InvalidInput, match="goal"):
        gym.make(env_id, goal="velocity")


def _march(origin, direction, lo, hi, low, high, step=1e-4):
    """The first t of 0, step, 2 step, ... where ``origin + t direction`` leaves [low, high] or is in a box."""
    t = np.arange(0.0, np.linalg.norm(high - low) / np.linalg.norm(direction) + 2 * step, step)  # to past the bounds
    p = origin + t[:, None] * direction
    stop = np.any((p < low) | (p > high), axis=1) | np.any(np.all((p[:, None] >= lo) & (p[:, None] <= hi), axis=2), axis=1)
    assert stop.any(), "the march never left the bounds"
    return t[np.argmax(stop)]


@pytest.mark.parametrize("env_id", ["lsd/Geometric2D-v0", "lsd/Geometric3D-v0", "lsd/NarrowGap2D-v0",
                                    "lsd/NarrowPassage-v0", "lsd/MazeHigh-v0"])
def test_rays_agree_with_a_brute_force_march(env_id):
    env = gym.make(env_id, rays=True)
    obs, _ = env.reset(seed=3)
    base = env.unwrapped
    k = base._position_dims()
    boxes = base.problem.boxes
    low, high = base.problem.space.low[:k], base.problem.space.high[:k]
    rng = np.random.default_rng(0)
    points = [base.state[:k]] + [rng.uniform(low, high) for _ in range(3)]
    for p in points:
        exact = ray_distances(p[None], base.ray_directions, boxes.lo, boxes.hi, low, high)[0]
        marched = np.array([_march(p, u, boxes.lo, boxes.hi, low, high) for u in base.ray_directions])
        assert np.allclose(exact, marched, atol=2e-4), (p, exact, marched)
    assert np.allclose(obs["rays"], base.ray_distances(), atol=1e-6)
    assert obs["rays"].shape == ({2: 16, 3: 26}[k],)


def test_ray_distances_batch_equals_rows_and_parallel_rays():
    rng = np.random.default_rng(1)
    lo = rng.uniform(0, 0.8, (6, 3))
    hi = lo + rng.uniform(0.05, 0.2, (6, 3))
    origins = rng.uniform(0, 1, (20, 3))
    for dirs in (ray_directions(3), ray_directions(3, 40)):
        batch = ray_distances(origins, dirs, lo, hi, np.zeros(3), np.ones(3))
        rows = np.array([ray_distances(o[None], dirs, lo, hi, np.zeros(3), np.ones(3))[0] for o in origins])
        assert np.array_equal(batch, rows) and batch.shape == (20, len(dirs))
    inside = ray_distances([[0.5, 0.5]], ray_directions(2, 4), [[0.4, 0.4]], [[0.6, 0.6]], [0, 0], [1, 1])
    assert np.all(inside == 0)
    np.testing.assert_allclose(np.linalg.norm(ray_directions(3, 26), axis=1), 1.0)


def test_bad_options_name_the_field():
    for kwargs, field in (({"reward_type": "shaped"}, "reward_type"), ({"collision": "bounce"}, "collision"),
                          ({"rays": -3}, "rays"), ({"rays": 5, "dim": 4}, "rays")):
        with pytest.raises(InvalidInput, match=field):
            gym.make("lsd/Geometric2D-v0", **kwargs)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", IDS)
def test_sb3_her_trains_on_the_sparse_variant(env_id):
    sb3 = pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3.her import HerReplayBuffer

    torch.set_num_threads(1)
    env = gym.make(env_id, reward_type="sparse", collision="stay", rays=True, max_episode_steps=50)
    model = sb3.SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                    replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
                    buffer_size=1000, learning_starts=100, batch_size=32, policy_kwargs={"net_arch": [16]}, seed=0, device="cpu")
    model.learn(300)
    assert model.num_timesteps == 300

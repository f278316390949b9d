"""lsd/LaneChange-v0: observations (flat and bicycle), the exact constant-jerk step and its check, the goal test,
the step cost, rays against a marching referee, rendering."""

import gymnasium as gym
import numpy as np
import pytest

import lsd_envs  # noqa: F401
from lsd_envs.envs.lane_change import bicycle_observation
from lsd_envs.worlds.lane_change import LaneChangeValidity, car_poses
from planners.errors import InvalidInput
from planners.systems.bicycle import flat_to_bicycle


def make(**kwargs):
    env = gym.make("lsd/LaneChange-v0", **kwargs)
    env.reset(seed=0)
    return env


def test_observation_is_the_state_and_the_bicycle_entry_what_it_determines():
    env = make(observation_layout="flat")
    base = env.unwrapped
    obs, *_ = env.step(np.array([0.5, 0.3, -0.2, -0.4], dtype=np.float32))
    s = base.state
    assert np.array_equal(obs["observation"], s.astype(np.float32))
    for c, (ix, iy) in enumerate(((0, 1), (2, 3))):
        flat = s[[ix, iy, 4 + ix, 4 + iy, 8 + ix, 8 + iy]][None]
        car = flat_to_bicycle(flat, 2.7)[0]
        kappa = np.tan(car[5]) / 2.7
        want = [car[2], car[3], car[4], kappa, car[5]]
        assert np.allclose(obs["bicycle"][5 * c:5 * c + 5], want, rtol=1e-6, atol=1e-7)
    full = make()                                   # the default: all 22 in `observation` (the layout)
    assert full.unwrapped.observation_layout == "full"
    o, *_ = full.step(np.array([0.5, 0.3, -0.2, -0.4], dtype=np.float32))
    assert o["observation"].shape == (22,) and "bicycle" not in o
    assert np.array_equal(o["observation"], bicycle_observation(full.unwrapped.state[None])[0].astype(np.float32))
    assert np.array_equal(o["observation"][12:], obs["bicycle"])
    with pytest.raises(InvalidInput, match="observation_layout"):
        gym.make("lsd/LaneChange-v0", observation_layout="bicycle")


def test_the_step_is_the_exact_constant_jerk_motion_and_the_fixed_time_connection():
    env = make()
    base = env.unwrapped
    a = base.state.copy()
    action = np.array([0.9, -0.6, -1.0, 0.25], dtype=np.float32)
    env.step(action)
    b = base.state
    jerk = action.astype(np.float64) * [8, 4, 8, 4]
    dt = base.dt
    # an independent integration: RK4 of p''' = j, 1000 steps
    x, h = a.copy(), dt / 1000

    def f(z):
        return np.concatenate([z[4:8], z[8:], jerk])
    for _ in range(1000):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert np.allclose(b, x, rtol=0, atol=1e-9)
    ti = base.problem.connection
    _, _, _, j = ti.trajectory(a[None], b[None], np.linspace(0, dt, 7), T=dt)
    assert np.allclose(j[0], jerk, atol=1e-6)                   # the connection of duration dt is the step
    w = ti.weights
    assert np.isclose(ti.costs_at(a[None], b[None], dt)[0], dt * (1 + w @ (jerk * jerk)), rtol=1e-9)
    assert np.isclose(base.step_cost(action), dt * (1 + w @ (jerk * jerk)), rtol=1e-12)


def test_executed_steps_that_pass_are_valid_at_ten_times_finer_resolution():
    env = make(collision="stay")
    base = env.unwrapped
    rng = np.random.default_rng(0)
    exact = LaneChangeValidity()
    passed = refused = 0
    for _ in range(300):
        a = base.state.copy()
        action = np.clip(base.reference_action(base.state, 1.0) + rng.uniform(-0.3, 0.3, 4), -1, 1).astype(np.float32)
        _, _, terminated, truncated, info = env.step(action)
        if info["collision"]:
            refused += 1
            assert np.array_equal(base.state, a)
            continue
        passed += 1
        b = base.state
        T, _, steps, _, _ = base.problem.motion.plan(a[None], b[None], base.dt)
        t = np.linspace(0, base.dt, 10 * max(int(steps[0]), 1) + 1)
        states = base.problem.connection.trajectory_states(a[None], b[None], t, T=base.dt)[0]
        assert np.all(base.problem.space.contains(states)) and np.all(exact(states))
        if terminated or truncated:
            break
    assert passed > 100


def test_driving_red_into_blue_is_a_collision():
    env = make()
    base = env.unwrapped
    s = base.state.copy()
    s[[0, 1, 2, 3]] = 100.0, 1.875, 104.0, 1.875        # red right behind blue in the same lane
    s[[4, 6]] = 30.0, 20.0
    s[[5, 7, 8, 9, 10, 11]] = 0.0
    base.state = s
    for _ in range(20):
        _, _, terminated, _, info = env.step(np.zeros(4, dtype=np.float32))
        if info["collision"]:
            break
    assert info["collision"] and terminated


def test_goal_test_is_the_goal_region_on_valid_states():
    env = make()
    base = env.unwrapped
    goal = base.problem.goal
    inside = goal.sample(300, rng=1)
    desired = base._desired_goal()
    ag = np.array([base._achieved_goal(s) for s in inside])
    assert base._goal_reached(ag, np.tile(desired, (len(ag), 1))).all()
    rng = np.random.default_rng(2)
    moved = inside + rng.normal(size=inside.shape) * [3, 0.3, 3, 0.3, 0, 0.2, 0, 0.2, 1.5, 0.3, 1.5, 0.3]
    moved = moved[base.problem.is_valid(moved)]
    ag = np.array([base._achieved_goal(s) for s in moved])
    ours = base._goal_reached(ag, np.tile(desired, (len(ag), 1)))
    assert np.array_equal(ours, goal.contains(moved)) and ours.sum() > 10 and (~ours).sum() > 10
    obs = env.unwrapped._observation()
    assert env.compute_reward(obs["desired_goal"], obs["desired_goal"], {"step_length": 0.0}) == 1.0


def _march(origin, direction, other, step=1e-3):
    """Distance along a ray to the road's edge or into the other car's rectangle, by marching (a referee)."""
    center, u = other
    n = np.array([-u[1], u[0]])
    t = 0.0
    while True:
        p = origin + t * direction
        if p[0] < 0 or p[0] > 400 or p[1] < 0 or p[1] > 7.5:
            return t
        r = p - center
        if abs(r @ u) <= 2.25 and abs(r @ n) <= 0.9:
            return t
        t += step


def test_rays_against_a_marching_referee():
    env = make(rays=12)
    base = env.unwrapped
    rng = np.random.default_rng(3)
    for _ in range(3):
        s = base.state.copy()
        s[2] = s[0] + rng.uniform(-6, 6)
        s[3] = rng.uniform(3.2, 5.0)
        s[[5, 7]] = rng.uniform(-2, 2, 2)
        if not base.problem.is_valid(s[None])[0]:
            continue
        d = base.ray_distances(s)
        center, u = car_poses(s[None])
        for c in range(2):
            for k, direction in enumerate(base.ray_directions):
                want = _march(center[0, c], direction, (center[0, 1 - c], u[0, 1 - c])) if d[12 * c + k] < 20 else None
                if want is not None:
                    assert abs(d[12 * c + k] - want) <= 2e-3, (c, k)


def test_render_draws_the_road_and_cars():
    env = make(render_mode="rgb_array")
    env.step(np.zeros(4, dtype=np.float32))
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.std() > 10

"""Spacecraft debris recovery: kinematics, exact validity, the grip goal, conservative motions, JSON and the env."""

import functools
import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import lsd_envs  # noqa: F401  (registers the ids)
from lsd.cli import main
from lsd_envs.arms import ArmGeometry, ArmsValidity
from lsd_envs.worlds.problem_io import planning_problem_from_dict
from lsd_envs.worlds.spacecraft import KEYS, SpacecraftSpec, random_spacecraft_world, spacecraft_bounds
from planners.conformance import check_result, planner_checks
from planners.errors import InvalidProblem, ProblemFileError
from planners.registry import PLANNERS


@pytest.fixture(scope="module")
def spec():
    return random_spacecraft_world(np.random.default_rng(0))


@pytest.fixture(scope="module")
def problem(spec):
    return spec.to_problem()


def random_states(n, seed, body=None):
    rng = np.random.default_rng(seed)
    x = np.hstack([rng.random((n, 3)), rng.uniform(-1, 1, (n, 3)), rng.uniform(-np.pi / 2, np.pi / 2, (n, 6))])
    if body is not None:
        x[:, :3] = body + rng.normal(scale=0.05, size=(n, 3))
    return x


def rot_z(a):
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


def rot_x(a):
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def test_forward_kinematics_is_the_issues_formula():
    arms = ArmGeometry(0.1, (0.08, 0.07), 0.01)
    x = random_states(20, 0)
    pts = arms.points(x)
    for i in range(20):
        p = x[i, :3]
        for arm, s in enumerate((1.0, -1.0)):
            al, b1, b2 = x[i, 6 + 3 * arm: 9 + 3 * arm]
            mount = p + np.array([0, s * 0.05, 0])
            elbow = mount + rot_z(al) @ rot_x(b1) @ np.array([0, s * 0.08, 0])
            hand = elbow + rot_z(al) @ rot_x(b1 + b2) @ np.array([0, s * 0.07, 0])
            assert np.allclose(pts[i, arm], [mount, elbow, hand], atol=1e-14)


def test_levers_bound_how_far_link_points_move():
    arms = ArmGeometry()
    x = random_states(300, 1)
    dq = np.random.default_rng(2).normal(scale=1e-4, size=(300, 6))
    y = x.copy()
    y[:, 6:] += dq
    moved = np.linalg.norm(arms.points(y) - arms.points(x), axis=3).max(axis=(1, 2))
    assert np.all(moved <= np.abs(dq) @ arms.levers * (1 + 1e-3) + 1e-15)


@pytest.mark.parametrize("margin", [0.0, 0.005])
def test_compiled_validity_equals_the_numpy_reference(spec, margin):
    valid = ArmsValidity(spec.arms(), spec.asteroids, margin=margin)
    x = np.concatenate([random_states(20_000, 3), random_states(20_000, 4, body=spec.start[:3])])
    got, want = valid(x), valid.reference(x)
    assert np.array_equal(got, want) and 0.05 < got.mean() < 0.95


def test_validity_against_dense_point_clouds(spec):
    """An independent check: points every 1 mm along every link, the body as a dense grid of its surface."""
    arms = spec.arms()
    valid = ArmsValidity(arms, spec.asteroids)
    x = random_states(200, 5, body=spec.start[:3])
    c, rad = spec.asteroids[:, :3], spec.asteroids[:, 3]
    t = np.linspace(0, 1, 161)[:, None]
    g = np.linspace(-0.05, 0.05, 21)
    face = np.array([[u, v] for u in g for v in g])
    for state, verdict in zip(x, valid(x)):
        pts = arms.points(state[None])[0]
        links = [pts[a, j] + t * (pts[a, j + 1] - pts[a, j]) for a in range(2) for j in range(2)]
        cloud = np.concatenate(links)
        body = np.concatenate([np.insert(face, axis, side, axis=1) for axis in range(3) for side in (-0.05, 0.05)])
        body = body + state[:3]
        hit_links = (np.linalg.norm(cloud[:, None] - c[None], axis=2) <= rad + arms.link_radius + 1e-4).any()
        hit_body = (np.linalg.norm(body[:, None] - c[None], axis=2) <= rad + 1e-4).any()
        outside = (cloud < arms.link_radius - 1e-4).any() or (cloud > 1 - arms.link_radius + 1e-4).any() or \
            (body < -1e-4).any() or (body > 1 + 1e-4).any()
        left, right = np.concatenate(links[:2]), np.concatenate(links[2:])
        arms_touch = (np.linalg.norm(left[:, None] - right[None], axis=2) <= 2 * arms.link_radius - 1e-3).any()
        fore = np.concatenate([links[1], links[3]]) - state[:3]
        fore_gap = np.linalg.norm(np.maximum(np.abs(fore) - 0.05, 0.0), axis=1)   # to the cube
        fore_in_body = (fore_gap <= arms.link_radius - 1e-3).any()
        if verdict:   # valid: the dense clouds find no contact (up to their spacing)
            assert not (hit_links or hit_body or outside or arms_touch or fore_in_body)
        elif not (hit_links or hit_body or outside):
            # invalid for a self-contact: the clouds find one within their spacing
            near = (np.linalg.norm(left[:, None] - right[None], axis=2) <= 2 * arms.link_radius + 2e-3).any()
            assert near or (fore_gap <= arms.link_radius + 2e-3).any()


def test_goal_draws_lie_in_the_region_and_contains_is_exact(problem):
    goal = problem.goal
    x = goal.sample(500, rng=1)
    assert goal.contains(x).all()
    mid, gap = goal.arms.end_effectors(x)
    assert np.all(np.linalg.norm(mid - goal.debris, axis=1) <= goal.grip_tolerance) and np.all(gap <= goal.max_gap)
    far = x.copy()
    far[:, 3] = 0.2                                   # too fast
    assert not goal.contains(far).any()
    assert goal.contains_state(goal.center) and problem.is_valid(goal.center[None])[0]
    assert problem.motion.is_valid(goal.center[None])[0]   # reachable by checked motions


def test_motion_checks_are_conservative_at_ten_times_finer_resolution(problem):
    rng = np.random.default_rng(6)
    a = problem.goal.sample(200, rng) * 0 + problem.start
    b = np.hstack([rng.random((200, 3)), rng.uniform(-0.3, 0.3, (200, 3)), rng.uniform(-1.5, 1.5, (200, 6))])
    b = b[problem.is_valid(b)]
    a = a[: len(b)]
    ok = problem.check_motions(a, b)
    exact = ArmsValidity(problem.goal.arms, problem.scene["asteroids"])
    fine = problem.motion.resolution / 10
    for i in np.flatnonzero(ok):
        pts, _ = problem.connection.discretize(a[i:i + 1], b[i:i + 1], fine)
        inside = np.all((pts >= problem.space.low) & (pts <= problem.space.high), axis=1)
        assert inside.all() and exact.reference(pts).all()
    assert 0 < ok.sum() < len(ok)


@pytest.mark.slow
def test_fmt_paths_recheck_at_ten_times_finer_resolution(problem):
    result = PLANNERS["fmt"](problem, seed=0).solve(n_samples=500)
    assert result.success and problem.goal.contains_state(result.path[-1])
    check_result(problem, result)
    pts = problem.connection.path_states(result.path, problem.motion.resolution / 10)
    assert ArmsValidity(problem.goal.arms, problem.scene["asteroids"]).reference(pts).all()


def _easy_problem():
    spec = random_spacecraft_world(np.random.default_rng(3), n_asteroids=5)
    return spec.to_problem()


def _cases():
    problem = _easy_problem()
    for name, cls in PLANNERS.items():
        for check_name, check in planner_checks(functools.partial(cls, seed=3), problem, n_samples=60):
            yield pytest.param(check, id=f"{name}-{check_name}")


@pytest.mark.slow
@pytest.mark.parametrize("check", list(_cases()))
def test_planner_conformance_on_the_spacecraft(check):
    check()


def test_json_round_trip_keys_and_extra(spec):
    data = spec.to_dict()
    assert list(data) == list(KEYS)
    assert data["system"] == "spacecraft" and data["dim"] == 12 and data["body_size"] == 0.1
    assert data["arm"] == {"link_lengths": [0.08, 0.08], "link_radius": 0.01}
    assert data["bounds"] == spacecraft_bounds().tolist() and len(data["asteroids"]) == 20
    assert (data["grip_tolerance"], data["max_gap"], data["max_speed"], data["joint_weight"]) == (0.02, 0.06, 0.1, 0.5)
    data["note"] = "kept"
    again = SpacecraftSpec.from_dict(json.loads(json.dumps(data)))
    assert again.to_dict() == data
    problem = planning_problem_from_dict(data)
    assert np.array_equal(problem.start, spec.start) and problem.dim == 12


@pytest.mark.parametrize(("key", "value", "words"), [
    ("asteroids", [[0.5, 0.5, 0.5]], "shape [1, 4]"),
    ("asteroids", [[0.5, 0.5, 0.5, -0.1]], "radii > 0"),
    ("start", [0.5] * 11, "shape [12]"),
    ("dim", 6, "12"),
    ("bounds", [[0] * 12, [1] * 12], "the system's bounds"),
    ("max_gap", 0, "> 0"),
    ("debris", [0.5, float("nan"), 0.5], "finite"),
])
def test_bad_fields_name_field_expectation_and_value(spec, key, value, words):
    data = spec.to_dict()
    data[key] = value
    with pytest.raises(ProblemFileError) as err:
        SpacecraftSpec.from_dict(data)
    assert err.value.field.startswith(key) and words in str(err.value)


def test_start_in_an_asteroid_is_an_invalid_problem(spec):
    data = spec.to_dict()
    data["asteroids"][0][:3] = data["start"][:3]
    with pytest.raises(InvalidProblem, match="start"):
        planning_problem_from_dict(data)


def test_env_passes_both_checkers_with_rl_options():
    for kwargs in ({}, {"reward_type": "sparse", "collision": "stay"}, {"reward_type": "dense", "rays": True}):
        env = gym.make("lsd/Spacecraft-v0", **kwargs)
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(gym.make("lsd/Spacecraft-v0", **kwargs))


def test_env_goal_reward_collision_and_render():
    env = gym.make("lsd/Spacecraft-v0", collision="stay", render_mode="rgb_array")
    obs, _ = env.reset(seed=1)
    base = env.unwrapped
    assert np.allclose(obs["desired_goal"], [*base.problem.goal.debris, 0.06, 0.1])
    goal = base.problem.goal.center
    achieved = base._achieved_goal(goal).astype(np.float32)
    assert env.compute_reward(achieved, obs["desired_goal"], {"step_length": 0.0}) == pytest.approx(1.0)
    # drive straight into the nearest asteroid with full thrust: a colliding step leaves the state unchanged
    c = base.world.asteroids[np.argmin(np.linalg.norm(base.world.asteroids[:, :3] - base.state[:3], axis=1)), :3]
    hit = False
    for _ in range(200):
        before = base.state.copy()
        thrust = np.clip((c - base.state[:3]) * 20 - base.state[3:6] * 2, -1, 1)
        obs, reward, terminated, truncated, info = env.step(np.concatenate([thrust, np.zeros(6)]).astype(np.float32))
        if info["collision"]:
            hit = True
            assert np.array_equal(base.state, before) and not terminated
            break
    assert hit
    assert env.render().shape == (400, 400, 3)


def test_rays_against_a_brute_force_march():
    env = gym.make("lsd/Spacecraft-v0", rays=True)
    env.reset(seed=2)
    base = env.unwrapped
    got = base.ray_distances()
    pos = base.state[:3]
    ast = base.world.asteroids
    for d, dist in zip(base.ray_directions, got):
        t = np.arange(0, 2.0, 1e-4)
        pts = pos + t[:, None] * d
        blocked = (np.linalg.norm(pts[:, None] - ast[None, :, :3], axis=2) <= ast[:, 3]).any(axis=1)
        blocked |= ((pts < 0) | (pts > 1)).any(axis=1)
        assert dist == pytest.approx(t[np.argmax(blocked)], abs=2e-4)


def test_cli_problem_and_plan(tmp_path, capsys):
    path = tmp_path / "sc.json"
    assert main(["problem", "--env", "lsd/Spacecraft-v0", "--seed", "3", "-o", str(path)]) == 0
    capsys.readouterr()
    assert main(["plan", "--problem", str(path), "--samples", "200", "--json", "--plot", str(tmp_path / "s.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_samples"] == 200 and (tmp_path / "s.png").stat().st_size > 1000


def test_bad_env_options_and_worlds_name_the_field(spec):
    from lsd_envs.worlds.spacecraft import GripGoal
    from planners.errors import InvalidInput
    env = gym.make("lsd/Spacecraft-v0")
    with pytest.raises(InvalidInput, match="system 'spacecraft'"):
        env.reset(options={"problem": {"system": "chain"}})
    fewer = spec.to_dict()
    fewer["asteroids"] = fewer["asteroids"][:5]
    with pytest.raises(InvalidInput) as err:
        env.reset(options={"problem": fewer})
    assert "20 asteroids" in str(err.value) and "5" in str(err.value)
    for kwargs, field in (({"n_asteroids": -1}, "n_asteroids"), ({"resolution": 0}, "resolution")):
        with pytest.raises(InvalidInput) as err:
            gym.make("lsd/Spacecraft-v0", **kwargs)
        assert err.value.field == field
    with pytest.raises(InvalidInput) as err:
        random_spacecraft_world(0, speed=2.0)
    assert err.value.field == "speed"
    with pytest.raises(InvalidInput) as err:
        ArmsValidity(spec.arms(), spec.asteroids)(np.zeros((3, 6)))
    assert err.value.field == "states" and "(n, 12)" in str(err.value)
    with pytest.raises(InvalidInput) as err:
        GripGoal(spec.arms(), spec.debris, max_gap=1e-4).sample(1, rng=0)
    assert err.value.field == "max_gap"
    cornered = spec.to_dict()
    cornered["debris"] = [0.0, 0.0, 0.0]      # the arms cannot hold it with the body inside the workspace
    with pytest.raises(InvalidInput) as err:
        planning_problem_from_dict(cornered)
    assert err.value.field == "debris"
    bad_arm = spec.to_dict()
    bad_arm["arm"] = [0.08, 0.08]
    with pytest.raises(ProblemFileError) as err:
        SpacecraftSpec.from_dict(bad_arm)
    assert err.value.field == "arm"

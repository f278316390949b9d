import json

import gymnasium as gym
import numpy as np
import pytest
from scipy import ndimage

import lsd_envs  # noqa: F401
from lsd_envs.envs.narrow_passage import NarrowPassageEnv
from lsd_envs.worlds.maze import maze_world
from lsd_envs.worlds.narrow_passage import (
    GAP_NAMES,
    NarrowPassageSpec,
    draw_gaps,
    narrow_passage_boxes,
    narrow_passage_world,
)
from lsd_envs.worlds.problem_io import double_integrator_from_dict, planning_problem_from_dict
from planners.conformance import check_result
from planners.core.motion import DiscreteMotionValidator
from planners.errors import InvalidInput, InvalidProblem, ProblemFileError
from planners.fmt import FMTStar

DW = 0.1


def free_mask_xy(boxes, cells=400):
    """Which cell centers of a fine x-y grid are outside every wall (an independent rasterization)."""
    c = (np.arange(cells) + 0.5) / cells
    x, y = np.meshgrid(c, c, indexing="ij")
    free = np.ones_like(x, dtype=bool)
    for lo, hi in boxes:
        free &= ~((x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1]))
    return free


def free_intervals(mask_line, cells=400):
    """Lengths of the runs of True in a boolean line of cells."""
    padded = np.concatenate([[False], mask_line, [False]]).astype(int)
    d = np.diff(padded)
    return (np.flatnonzero(d == -1) - np.flatnonzero(d == 1)) / cells


def test_gaps_in_documented_ranges_and_passages_distinct():
    for seed in range(300):
        g1x, g1y, g2x, g2y, g3x = draw_gaps(seed)
        assert 0.35 <= g1y <= 0.65 and 0.35 <= g2x <= 0.65
        assert 0.05 <= g1x and g1x + DW <= g2x - DW - 0.05 + 1e-12  # left of the y-wall
        assert g2x + 0.05 <= g3x <= 0.85  # right of it, inside the bound
        assert g3x > g1x + DW
        below = g2y + DW <= g1y - DW - 0.05 + 1e-12
        above = g2y >= g1y + 0.05
        assert (below or above) and 0.05 <= g2y <= 0.85


def test_walls_have_the_reference_boxes_full_height_and_gap_widths():
    gaps = [0.1, 0.5, 0.45, 0.2, 0.7]
    boxes = narrow_passage_boxes(gaps)
    expected = [[[0, 0.4], [0.1, 0.5]], [[0.35, 0], [0.45, 0.2]], [[0.35, 0.3], [0.45, 1]],
                [[0.2, 0.4], [0.7, 0.5]], [[0.8, 0.4], [1, 0.5]]]
    assert np.allclose(boxes[:, :, :2], expected, atol=1e-15)
    assert np.all(boxes[:, 0, 2] == -0.5) and np.all(boxes[:, 1, 2] == 1.5)
    for seed in range(20):
        spec = narrow_passage_world(seed)
        g1x, g1y, g2x, g2y, g3x = spec.gaps
        free = free_mask_xy(spec.boxes)
        row = free[:, int((g1y - DW / 2) * 400)]  # a line inside the x-wall
        col = free[int((g2x - DW / 2) * 400), :]  # a line inside the y-wall
        assert free_intervals(row) == pytest.approx([DW, DW], abs=0.006)  # two gaps
        assert free_intervals(col) == pytest.approx([DW], abs=0.006)  # one gap
        assert row[int((g1x + DW / 2) * 400)] and row[int((g3x + DW / 2) * 400)] and col[int((g2y + DW / 2) * 400)]


def test_the_three_passages_join_all_four_rooms():
    for seed in range(50):
        spec = narrow_passage_world(seed)
        labels, count = ndimage.label(free_mask_xy(spec.boxes, cells=200))
        assert count == 1, f"seed {seed}: {count} free components"


def test_start_and_goal_distribution():
    for seed in range(40):
        spec = narrow_passage_world(seed)
        problem = spec.to_problem()
        assert problem.is_valid(np.stack([spec.start, spec.goal])).all()
        assert np.linalg.norm(spec.start[:3] - spec.goal[:3]) >= 0.5
        assert np.all(np.abs(spec.start[3:]) <= 0.25) and np.all(np.abs(spec.goal[3:]) <= 0.25)
        # the whole goal box is collision-free
        assert problem.is_valid(problem.goal.sample(200, rng=seed)).all()
        assert spec.goal_tolerance.tolist() == [0.05] * 3 + [0.25] * 3


def test_occupancy_is_the_paper_grid_and_conditioning_has_133_values():
    env = NarrowPassageEnv()
    obs, _ = env.reset(seed=3)
    pts = np.linspace(0, 1, 11)
    expected = np.ones((11, 11))
    for i, x in enumerate(pts):
        for j, y in enumerate(pts):
            for lo, hi in env.world.boxes:
                if lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]:
                    expected[i, j] = 0
    assert np.array_equal(obs["occupancy"], expected.ravel())
    y = env.conditioning_vector()
    assert y.shape == (133,) and y.dtype == np.float32
    assert np.allclose(y[:6], env.problem.start) and np.allclose(y[6:12], env.problem.goal.center)
    assert np.array_equal(y[12:], expected.ravel())
    assert np.allclose(obs["gaps"], env.world.gaps)


def test_reset_matches_the_generator_with_the_same_seed():
    env = gym.make("lsd/NarrowPassage-v0")
    env.reset(seed=11)
    spec = narrow_passage_world(np.random.default_rng(11))
    assert np.array_equal(env.unwrapped.world.gaps, spec.gaps)
    assert np.array_equal(env.unwrapped.problem.start, spec.start)


def test_json_round_trip_exact_and_planning_problem():
    env = NarrowPassageEnv()
    env.reset(seed=4)
    data = env.problem_dict()
    assert data["system"] == "double_integrator" and data["world"] == "narrow_passage"
    assert data["dim"] == 6 and data["position_dims"] == 3 and len(data["boxes"]) == 5
    assert data["bounds"] == [[0, 0, 0, -1, -1, -1], [1, 1, 1, 1, 1, 1]]
    text = json.dumps(data)
    again = double_integrator_from_dict(json.loads(text))
    assert again.to_dict() == data
    problem = planning_problem_from_dict(json.loads(text))
    assert np.array_equal(problem.start, env.problem.start)
    assert np.array_equal(problem.goal.tolerance, env.problem.goal.tolerance)
    assert np.array_equal(problem.boxes.lo, env.problem.boxes.lo)
    obs_a = env._observation()
    obs_b, _ = env.reset(options={"problem": json.loads(text)})
    for key in obs_a:
        assert np.array_equal(obs_a[key], obs_b[key]), key


def good_dict():
    return narrow_passage_world(0).to_dict()


@pytest.mark.parametrize("field", ["start", "goal", "goal_tolerance", "gaps"])
def test_missing_field(field):
    data = good_dict()
    del data[field]
    with pytest.raises(ProblemFileError, match=f"{field}: expected this field to be present"):
        double_integrator_from_dict(data)


@pytest.mark.parametrize("key,value,match", [
    ("system", "dubins", "system: expected 'double_integrator'"),
    ("world", "forest", "world: expected one of"),
    ("start", [0.5] * 4, r"start: expected numbers of shape \[6\]"),
    ("goal_tolerance", [0.05, 0.05, 0.05, 0.25, 0.25, 0], "goal_tolerance: expected numbers > 0"),
    ("resolution", -1, "resolution: expected a finite number > 0"),
    ("gaps", {"g1x": 0.1}, "gaps: expected an object with the keys"),
    ("gaps", dict(zip(GAP_NAMES, [0.5, 0.5, 0.5, 0.5, 0.55])), "gaps: expected g1x \\+ wall_thickness <= g3x"),
    ("dim", 4, r"dim: expected the value the world defines \(6\)"),
    ("bounds", [[0] * 6, [1] * 6], "bounds: expected the value the world defines"),
    ("boxes", [], "boxes: expected the value the world defines"),
])
def test_bad_fields_name_the_field(key, value, match):
    data = good_dict()
    data[key] = value
    with pytest.raises(ProblemFileError, match=match):
        double_integrator_from_dict(data)


def test_start_in_a_wall_is_caught_when_building_the_problem():
    data = good_dict()
    g = data["gaps"]
    data["start"] = [g["g2x"] - DW / 2, 0.01, 0.5, 0, 0, 0]
    with pytest.raises(InvalidProblem, match="start: expected a collision-free state"):
        planning_problem_from_dict(data)


def test_bad_arguments_and_options():
    with pytest.raises(InvalidInput, match="speed"):
        NarrowPassageEnv(speed=2.0)
    with pytest.raises(InvalidInput, match="dt"):
        NarrowPassageEnv(dt=0)
    env = NarrowPassageEnv()
    with pytest.raises(InvalidInput, match="options\\['problem'\\]"):
        env.reset(options={"problem": maze_world(0)})


def open_problem(start, goal):
    """A narrow passage with the walls far from the test motions (they live near x = 0.2..0.5)."""
    return NarrowPassageSpec(np.array([0.05, 0.5, 0.4, 0.1, 0.7]), np.asarray(start, float), np.asarray(goal, float),
                             np.array([0.05] * 3 + [0.25] * 3))


def test_step_integrates_exactly_and_reward_is_the_double_integrator_cost():
    env = NarrowPassageEnv()
    env.reset(options={"problem": open_problem([0.8, 0.8, 0.5, 0.1, 0, 0], [0.8, 0.2, 0.5, 0, 0, 0])})
    a = np.array([0.5, -1.0, 0.0], dtype=np.float32)
    obs, reward, term, trunc, info = env.step(a)
    acc, dt = a.astype(float) * 2.0, 0.05
    expected = np.concatenate([[0.8, 0.8, 0.5] + np.array([0.1, 0, 0]) * dt + 0.5 * acc * dt**2,
                               np.array([0.1, 0, 0]) + acc * dt])
    assert np.allclose(obs["observation"], expected, atol=1e-7)
    assert info["step_length"] == pytest.approx(dt * (1 + acc @ acc))
    assert reward == pytest.approx(-dt * (1 + acc @ acc)) and not term and not info["collision"]


def test_collision_with_a_wall_terminates_and_stays_put():
    env = NarrowPassageEnv()
    # y-wall at x in [0.3, 0.4]; start just right of it, moving into it
    start = [0.405, 0.8, 0.5, -1.0, 0, 0]
    env.reset(options={"problem": open_problem(start, [0.8, 0.2, 0.5, 0, 0, 0])})
    _, reward, term, _, info = env.step(np.zeros(3, dtype=np.float32))
    assert term and info["collision"] and reward == pytest.approx(-0.05 - 1.0)
    assert np.array_equal(env.state, start)


def test_leaving_the_velocity_bounds_is_a_collision():
    env = NarrowPassageEnv()
    env.reset(options={"problem": open_problem([0.6, 0.8, 0.5, 0.99, 0, 0], [0.8, 0.2, 0.5, 0, 0, 0])})
    _, _, term, _, info = env.step(np.array([1.0, 0, 0], dtype=np.float32))
    assert term and info["collision"]


def test_reaching_the_goal_box_succeeds_and_reward_is_vectorized():
    env = NarrowPassageEnv()
    goal = np.array([0.8, 0.2, 0.5, 0, 0, 0])
    env.reset(options={"problem": open_problem(goal + [0, 0, 0, 0.3, 0, 0], goal)})  # too fast: not in the goal
    assert not env.problem.goal.contains_state(env.state)
    _, reward, term, _, info = env.step(np.array([-1.0, 0, 0], dtype=np.float32))  # brake to 0.2
    assert term and info["is_success"] and reward == pytest.approx(-0.05 * (1 + 4) + 1.0)
    ag = np.stack([goal + [0.04, 0, 0, 0.24, 0, 0], goal + [0.06, 0, 0, 0, 0, 0], goal + [0, 0, 0, 0, 0.3, 0]])
    infos = [{"step_length": 0.05, "collision": False}] * 3
    assert env.compute_reward(ag, np.repeat(goal[None], 3, 0), infos).tolist() == pytest.approx([0.95, -0.05, -0.05])


def test_validator_rejects_trajectories_leaving_the_bounds():
    problem = open_problem([0.9, 0.8, 0.5, 1.0, 0, 0], [0.95, 0.8, 0.5, 0, 0, 0]).to_problem()
    a, b = problem.start, problem.goal.center  # both valid; the 2PBVP overshoots to x ≈ 1.19
    pos = problem.connection.path_states(np.stack([a, b]), 0.01)[:, 0]
    assert pos.max() > 1.1
    assert not problem.motion.check_motion(a, b)


def test_validator_velocity_peak_is_exact():
    problem = open_problem([0.1, 0.8, 0.5, 0.97, 0, 0], [0.9, 0.8, 0.5, 0.97, 0, 0]).to_problem()
    di = problem.connection
    rng = np.random.default_rng(0)
    a = problem.space.sample_uniform(400, rng)
    b = a.copy()
    b[:, :3] = np.clip(a[:, :3] + rng.normal(scale=0.3, size=(400, 3)), 0, 1)
    exact = problem.motion._velocity_in_bounds(a, b)
    T = di.optimal_times(a, b)
    _, vel, _ = di.trajectory(a, b, np.linspace(0, 1, 4001)[None] * T[:, None])
    dense = np.all(np.abs(vel) <= 1 + 1e-9, axis=(1, 2))
    assert np.array_equal(exact, dense) and 0 < exact.sum() < 400
    # the two states of the velocity example: v peaks at ≈ 1.0099 midway
    assert not problem.motion._velocity_in_bounds(problem.start[None], problem.goal.center[None])[0]


def test_accepted_motions_pass_a_ten_times_finer_check():
    problem = narrow_passage_world(2).to_problem()
    rng = np.random.default_rng(1)
    a = problem.space.sample_uniform(3000, rng)
    a = a[problem.is_valid(a)]
    b = a + rng.normal(scale=0.05, size=a.shape)
    keep = problem.is_valid(b)
    a, b = a[keep], b[keep]
    ok = problem.check_motions(a, b)
    fine = DiscreteMotionValidator(problem.is_valid, problem.connection, 0.002).check_motions(a[ok], b[ok])
    assert ok.sum() > 100 and fine.all()


@pytest.mark.parametrize("seed", [0, 3])
def test_fmt_solves_a_seeded_problem_and_the_path_conforms(seed):
    env = NarrowPassageEnv()
    env.reset(seed=seed)
    problem = env.problem
    result = FMTStar(problem, seed=0).solve(n_samples=1000)
    assert result.success
    check_result(problem, result)
    assert np.isclose(result.cost, problem.path_cost(result.path))

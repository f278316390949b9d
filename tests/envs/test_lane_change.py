"""The lane-change world: exact state checks against independent referees, conservative motion checks rechecked at
10x finer resolution, the goal region, and the JSON schema's validation."""

import dataclasses
import json

import numpy as np
import pytest

from lsd_envs.worlds.lane_change import (
    CAR_LENGTH,
    CAR_WIDTH,
    LaneChangeSpec,
    LaneChangeValidity,
    car_poses,
    lane_change_bounds,
    random_lane_change_world,
)
from lsd_envs.worlds.problem_io import world_from_dict
from planners.errors import InvalidInput, ProblemFileError
from planners.fmt import FMTStar
from planners.samplers.base import Sampler


def corners(states):
    """The four corners (n, 2, 4, 2) of both cars' rectangles, from the poses."""
    center, u = car_poses(states)
    n = np.stack([-u[..., 1], u[..., 0]], axis=-1)
    out = []
    for s, t in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        out.append(center + s * CAR_LENGTH / 2 * u + t * CAR_WIDTH / 2 * n)
    return np.stack(out, axis=2)


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def polygons_overlap(P, Q):
    """Two convex quadrilaterals (4, 2) overlap: a proper edge crossing, or a vertex of one strictly inside the
    other (an independent referee of the separating-axis test; touching is measure zero in random draws)."""
    for i in range(4):
        a, b = P[i], P[(i + 1) % 4]
        for j in range(4):
            c, d = Q[j], Q[(j + 1) % 4]
            if _cross(a, b, c) * _cross(a, b, d) < 0 and _cross(c, d, a) * _cross(c, d, b) < 0:
                return True
    for A, B in ((P, Q), (Q, P)):
        for v in A:
            signs = [_cross(B[i], B[(i + 1) % 4], v) for i in range(4)]
            if all(s > 0 for s in signs) or all(s < 0 for s in signs):
                return True
    return False


def random_states(n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = lane_change_bounds()
    x = lo + rng.random((n, 12)) * (hi - lo)
    x[:, 2] = x[:, 0] + rng.uniform(-8, 8, n)          # cars close, so both outcomes occur
    x[:, [8, 9, 10, 11]] *= 0.3
    return x


def test_car_overlap_matches_an_edge_crossing_referee():
    x = random_states(3000, 0)
    check = LaneChangeValidity()
    ours = ~check.geometry_valid(x)
    k = corners(x)
    road = np.all((k[..., 1] >= 0) & (k[..., 1] <= 7.5), axis=(1, 2))
    overlap = np.array([polygons_overlap(k[i, 0], k[i, 1]) for i in range(len(x))])
    assert np.array_equal(ours, overlap | ~road)
    assert overlap.sum() > 100 and (~overlap & road).sum() > 100


def test_road_check_matches_the_corners():
    x = random_states(5000, 1)
    x[:, 2] += 100.0                                    # cars apart: only the road decides
    k = corners(x)
    road = np.all((k[..., 1] >= 0) & (k[..., 1] <= 7.5), axis=(1, 2))
    assert np.array_equal(LaneChangeValidity().geometry_valid(x), road)
    assert road.sum() > 100 and (~road).sum() > 100


def test_lateral_acceleration_limit():
    x = random_states(2000, 2)
    x[:, 2] += 100.0
    check = LaneChangeValidity()
    a_lat = check.lateral_accelerations(x)
    assert np.array_equal(check(x), check.geometry_valid(x) & np.all(np.abs(a_lat) <= 4.0, axis=1))


def _edges(problem, n, seed):
    """Edges of 1-2 s between perturbed states along the problem's start, both cars drifting between lanes."""
    rng = np.random.default_rng(seed)
    s = problem.start
    a = np.repeat(s[None], n, axis=0)
    a[:, [0, 2]] += rng.uniform(0, 200, (n, 1))
    a[:, 2] += rng.uniform(-10, 10, n)
    a[:, [1, 3]] = rng.uniform(1.2, 6.3, (n, 2))
    a[:, [5, 7]] = rng.uniform(-1, 1, (n, 2))
    dt = rng.uniform(1.0, 2.0, (n, 1))
    b = a.copy()
    b[:, :4] += a[:, 4:8] * dt
    b[:, [1, 3]] = rng.uniform(1.2, 6.3, (n, 2))
    b[:, [5, 7]] = rng.uniform(-1, 1, (n, 2))
    b[:, [0, 2]] += rng.normal(0, 2, (n, 2))
    return a, b


def test_motion_checks_are_conservative_at_ten_times_finer_resolution():
    spec = random_lane_change_world(np.random.default_rng(3))
    problem = spec.to_problem()
    motion = problem.motion
    a, b = _edges(problem, 1500, 4)
    keep = problem.is_valid(a) & problem.is_valid(b)
    a, b = a[keep], b[keep]
    ok = motion.check_motions(a, b)
    assert ok.sum() >= 50 and (~ok).sum() >= 50
    T, coef, steps, _, _ = motion.plan(a[ok], b[ok])
    exact = LaneChangeValidity()
    ti = problem.connection
    for e in range(int(ok.sum())):
        t = np.linspace(0.0, T[e], 10 * steps[e] + 1)
        states = ti.trajectory_states(a[ok][e:e + 1], b[ok][e:e + 1], t, T=T[e:e + 1])[0]
        assert np.all(problem.space.contains(states)) and np.all(exact(states)), e


def test_a_pass_through_the_other_car_is_refused_though_its_ends_are_valid():
    spec = random_lane_change_world(np.random.default_rng(5))
    problem = spec.to_problem()
    a = np.zeros((1, 12))
    a[0, [0, 2]] = 50.0, 60.0
    a[0, [1, 3]] = 1.875, 1.875
    a[0, [4, 6]] = 30.0, 20.0                           # red behind and faster, same lane
    b = a.copy()
    b[0, 0], b[0, 2] = 50.0 + 30.0 * 1.5, 60.0 + 20.0 * 1.5   # after 1.5 s red is 5 m ahead: it drove through blue
    assert problem.is_valid(a).all() and problem.is_valid(b).all()
    assert not problem.motion.check_motions(a, b)[0]


def test_goal_region():
    spec = random_lane_change_world(np.random.default_rng(6))
    problem = spec.to_problem()
    goal = problem.goal
    draws = goal.sample(500, rng=0)
    assert goal.contains(draws).all() and problem.is_valid(draws).all()
    assert np.all(draws[:, 0] >= spec.exit_x[0]) and np.all(draws[:, 2] >= spec.exit_x[1])
    assert np.all(np.abs(draws[:, [1, 3]] - spec.targets()) <= 0.4)
    moved = draws.copy()
    moved[:, 5] = 0.5                                    # red still moving sideways
    assert not goal.contains(moved).any()
    assert problem.motion.is_valid(goal.center[None])[0] and goal.contains_state(goal.center)


def test_goal_states_are_drawn_from_the_goal_region_and_do_not_depend_on_the_start():
    spec = random_lane_change_world(np.random.default_rng(6))
    problem = spec.to_problem()
    anchors = problem.goal.anchor_states
    assert anchors.shape == (8, 12) and np.array_equal(anchors, spec.goal_states)
    assert np.array_equal(problem.goal.center, anchors[0])
    assert problem.goal.contains(anchors).all() and problem.motion.is_valid(anchors).all()
    moved = LaneChangeSpec.from_dict({**spec.to_dict(), "start": (spec.start + np.r_[1.0, 0, 1.0, 0, 0.5, 0, -0.5,
                                                                                        0, 0, 0, 0, 0]).tolist()})
    assert np.array_equal(moved.to_problem().goal.anchor_states, anchors)       # another start, the same goals
    data = spec.to_dict()
    del data["goal_states"]                       # a file must hold them: a default would be another problem
    with pytest.raises(ProblemFileError, match="goal_states") as err:
        LaneChangeSpec.from_dict(data)
    assert err.value.field == "goal_states"
    built = dataclasses.replace(spec, goal_states=None)     # a spec built in code: K draws from a fixed seed
    one = built.to_problem().goal.anchor_states
    again = dataclasses.replace(built, start=moved.start).to_problem().goal.anchor_states
    assert one.shape == (8, 12) and np.array_equal(again, one)              # the start is never read
    assert random_lane_change_world(np.random.default_rng(6), goal_samples=3).goal_states.shape == (3, 12)
    with pytest.raises(InvalidInput, match="goal_samples"):
        random_lane_change_world(np.random.default_rng(6), goal_samples=0)
    bad = spec.to_dict()
    bad["goal_states"] = [spec.start.tolist()]
    with pytest.raises(ProblemFileError) as err:
        LaneChangeSpec.from_dict(bad)
    assert err.value.field == "goal_states"
    bad["goal_states"] = []
    with pytest.raises(ProblemFileError, match="goal_states"):
        LaneChangeSpec.from_dict(bad)


def test_json_round_trip_and_registered_world():
    spec = random_lane_change_world(np.random.default_rng(7))
    data = json.loads(json.dumps(spec.to_dict()))
    again = world_from_dict(data)
    assert isinstance(again, LaneChangeSpec) and again.to_dict() == spec.to_dict()
    assert np.array_equal(again.to_problem().goal.center, spec.to_problem().goal.center)
    assert data["exits"][0]["car"] == "red" and len(spec.conditioning_vector()) == 16


@pytest.mark.parametrize("change, field", [
    ({"resolution": 0.0}, "resolution"),
    ({"resolution": 0.9}, "resolution"),
    ({"start": [0.0] * 11}, "start"),
    ({"exits": [{"car": "red", "x": 300.0, "lane": 1}]}, "exits"),
    ({"exits": [{"car": "red", "x": 300.0, "lane": 2}, {"car": "blue", "x": 300.0, "lane": 0}]}, "exits[0].lane"),
    ({"exits": [{"car": "red", "x": 900.0, "lane": 1}, {"car": "blue", "x": 300.0, "lane": 0}]}, "exits[0].x"),
    ({"exits": [{"car": "red", "x": 1.0, "lane": 1}, {"car": "blue", "x": 300.0, "lane": 0}]}, "exits"),
    ({"road": {"length": 300.0, "lane_width": 3.75, "lanes": 2}}, "road"),
    ({"weights": [0.02, -1.0]}, "weights"),
    ({"goal_tolerance": {"y": 0.4, "speed": 1.0}}, "goal_tolerance"),
    ({"limits": {"a_lat": 4.0, "steer_rate": 0.4}}, "limits.steer_rate"),
    ({"safety_margin": -0.1}, "safety_margin"),
    ({"dim": 22}, "dim"),
])
def test_bad_problem_files_name_the_field(change, field):
    data = random_lane_change_world(np.random.default_rng(8)).to_dict()
    data.update(change)
    with pytest.raises(ProblemFileError) as err:
        LaneChangeSpec.from_dict(data)
    assert err.value.field == field


def test_same_seed_same_world():
    one = random_lane_change_world(np.random.default_rng(9)).to_dict()
    assert one == random_lane_change_world(np.random.default_rng(9)).to_dict()


class DirectEdgeSampler(Sampler):
    """A straight-forward heuristic: states along the optimal edges from the start to goal-region draws, perturbed
    (σ = 0.3 m in position, 0.09 in velocity and acceleration), the invalid ones rejected."""

    def __init__(self, problem, rng=None):
        super().__init__(rng)
        self.problem, self.dim = problem, problem.dim

    def sample(self, n):
        p, out, have = self.problem, [], 0
        scale = np.r_[np.full(4, 0.3), np.full(8, 0.09)]
        while have < n:
            goal = p.goal.sample(2 * n, rng=self.rng)
            start = np.repeat(p.start[None], 2 * n, axis=0)
            T = p.connection.optimal_times(start, goal)
            t = (self.rng.random(2 * n) * T)[:, None]
            x = p.connection.trajectory_states(start, goal, t, T=T)[:, 0]
            x = x + self.rng.normal(size=x.shape) * scale
            x = x[p.is_valid(x)]
            out.append(x)
            have += len(x)
        return np.concatenate(out)[:n]


def recheck_plan(problem, path):
    """The plan's every edge at 10x the motion check's time steps: in bounds and valid by the exact state check."""
    assert np.array_equal(path[0], problem.start) and problem.goal.contains_state(path[-1])
    a, b = path[:-1], path[1:]
    T, _, steps, _, _ = problem.motion.plan(a, b)
    assert np.all(steps >= 1)
    exact = LaneChangeValidity()
    for e in range(len(a)):
        t = np.linspace(0.0, T[e], 10 * steps[e] + 1)
        states = problem.connection.trajectory_states(a[e:e + 1], b[e:e + 1], t, T=T[e:e + 1])[0]
        assert np.all(problem.space.contains(states)) and np.all(exact(states)), e
        assert np.allclose(states[[0, -1]], [a[e], b[e]], atol=1e-9)
    return float(np.sum(problem.connection.costs(a, b)))


def test_fmt_with_uniform_samples_plans_a_lane_change_that_passes_a_ten_times_finer_check():
    problem = random_lane_change_world(np.random.default_rng(0)).to_problem()
    starts = np.repeat(problem.start[None], len(problem.goal.anchor_states), axis=0)
    assert not problem.check_motions(starts, problem.goal.anchor_states).any()       # no direct edge
    result = FMTStar(problem, seed=0).solve(n_samples=1000)
    assert result.success and len(result.path) >= 3
    assert np.isclose(recheck_plan(problem, result.path), result.cost, rtol=1e-9)


def test_fmt_with_a_heuristic_sampler_plans_where_uniform_samples_do_not():
    problem = random_lane_change_world(np.random.default_rng(1)).to_problem()
    starts = np.repeat(problem.start[None], len(problem.goal.anchor_states), axis=0)
    assert not problem.check_motions(starts, problem.goal.anchor_states).any()       # no direct edge
    assert not FMTStar(problem, seed=0).solve(n_samples=500).success
    result = FMTStar(problem, DirectEdgeSampler(problem), seed=0).solve(n_samples=500)
    assert result.success
    assert np.isclose(recheck_plan(problem, result.path), result.cost, rtol=1e-9)

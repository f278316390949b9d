"""The scripted lane-change drivers: reproducible to the byte, accepted episodes valid at 10x finer resolution,
trajectories of the joint triple integrator, rejections counted."""

import numpy as np
import pytest

from lsd.drivers import DT, demonstrations, drive, lane_change_world
from lsd_envs.worlds.lane_change import LaneChangeValidity
from planners.errors import InvalidInput


def test_same_seed_same_bytes_and_parameters_recorded():
    spec = lane_change_world(0)
    one, two = drive(spec, 0), drive(spec, 0)
    assert one.states.tobytes() == two.states.tobytes() and one.params == two.params
    assert set(one.params) >= {"v0", "T", "a", "b", "T_lc", "D_mand"} and len(one.params["v0"]) == 2
    assert drive(spec, 1).states.tobytes() != one.states.tobytes()
    with pytest.raises(InvalidInput, match="seed"):
        drive(spec, -1)


def test_an_accepted_episode_reaches_the_goal_and_is_valid_at_ten_times_finer_resolution():
    spec = lane_change_world(0)
    ep = drive(spec, 0)
    problem = spec.to_problem()
    assert ep.accepted and problem.goal.contains_state(ep.states[-1])
    assert np.array_equal(ep.states[0], spec.start)
    # rebuild the 20 Hz trajectory from the recorded jerks (exact constant-jerk steps) and recheck it finely
    s, exact = spec.start.copy(), LaneChangeValidity()
    t = np.linspace(0, DT, 11)[:, None]
    for j in ep.jerks:
        p, v, a = s[:4], s[4:8], s[8:]
        fine = np.hstack([p + v * t + a * t**2 / 2 + j * t**3 / 6, v + a * t + j * t**2 / 2, a + j * t])
        assert np.all(problem.space.contains(fine)) and np.all(exact(fine))
        s = fine[-1]
    assert np.allclose(s, ep.states[-1], atol=1e-9)
    w = np.tile(spec.weights, 2)
    assert np.isclose(ep.cost, ep.duration + DT * np.sum(ep.jerks**2 @ w))


def test_demonstrations_count_rejections_and_keep_k_states_per_problem():
    out = demonstrations(range(6), states_per_problem=20)
    assert len(out["seeds"]) + len(out["rejected"]) == 6 and 0 in out["seeds"]
    assert out["states"].shape == (20 * len(out["seeds"]), 12) and out["conditioning"].shape[1] == 16
    assert all(isinstance(reason, str) for reason in out["rejected"].values())


def test_most_episodes_are_accepted_and_every_rejection_has_one_of_the_stated_reasons():
    from lsd.drivers import REASONS

    out = demonstrations(range(20), states_per_problem=5)
    assert len(out["seeds"]) >= 14                        # 165 of seeds 0-199 are accepted
    assert all(reason.split(" (")[0] in REASONS for reason in out["rejected"].values())
    assert np.all(out["states"][:, [4, 6]] >= 15.0) and np.all(out["states"][:, [8, 10]] >= -6.0)

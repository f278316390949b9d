"""The start–goal distance curriculum (lsd.rl.curriculum): its schedule, seeded redraws, the single-env
wrapper, the batched env's resets, the config and the CLI."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

from lsd.cli import main
from lsd.rl.config import RLConfig
from lsd.rl.curriculum import (
    Curriculum,
    CurriculumSchedule,
    StartGoalCurriculum,
    draw_within,
    goal_space_diameter,
    parse_curriculum,
)
from lsd.rl.envs import make_rl_env
from lsd.rl.vector_env import BoxWorldVecEnv
from planners.errors import InvalidInput


def _start_goal_distance(env) -> float:
    """From the world itself, not from the observation the wrapper reads."""
    base = env.unwrapped
    return float(np.linalg.norm(np.asarray(base.problem.start, float) - np.asarray(base.problem.goal.center, float)))


@pytest.mark.parametrize("bad", [0, 0.0, -0.1, 1.5, math.nan, math.inf, True, "0.5"])
def test_curriculum_refuses_a_start_outside_0_1(bad):
    with pytest.raises(InvalidInput, match="curriculum"):
        Curriculum(bad, 100)


@pytest.mark.parametrize("steps, draws", [(0, 50), (-5, 50), (100, 0), (1.5, 50)])
def test_curriculum_refuses_bad_counts(steps, draws):
    with pytest.raises(InvalidInput):
        Curriculum(0.5, steps, draws)


def test_the_limit_grows_linearly_then_lifts():
    c = Curriculum(0.2, 1000)
    assert c.fraction(0) == pytest.approx(0.2)
    assert c.fraction(500) == pytest.approx(0.6)
    assert c.fraction(999) == pytest.approx(0.2 + 0.8 * 0.999)
    assert c.fraction(1000) == math.inf and c.fraction(10**9) == math.inf
    schedule = CurriculumSchedule(c)
    schedule.steps_done = 250
    assert schedule.limit(2.0) == pytest.approx(2.0 * 0.4)


def test_parse_curriculum():
    assert parse_curriculum("0.25:2000") == Curriculum(0.25, 2000, 50)
    assert parse_curriculum("1:7:3") == Curriculum(1.0, 7, 3)
    for bad in ("0.25", "a:10", "0.5:x", "0.5:10:2:1", "", "0:10"):
        with pytest.raises(InvalidInput, match="curriculum"):
            parse_curriculum(bad)


def test_draw_within_keeps_the_first_within_else_resets_to_the_nearest():
    calls = []

    def reset(seed):
        calls.append(seed)
        return float(seed % 1000)

    draws, within = draw_within(reset, 500.0, np.random.default_rng(0), 50)
    assert within and 1 <= draws <= 50 and calls[-1] % 1000 <= 500 and len(calls) == draws
    assert all(s % 1000 > 500 for s in calls[:-1])
    calls.clear()
    draws, within = draw_within(reset, -1.0, np.random.default_rng(0), 7)
    assert (draws, within) == (7, False) and len(calls) == 8
    assert calls[-1] == min(calls[:-1], key=lambda s: s % 1000)  # the nearest drawn is the problem left
    calls.clear()
    assert draw_within(reset, math.inf, np.random.default_rng(0), 7) == (1, True) and len(calls) == 1


def test_the_wrapper_keeps_problems_within_the_limit_and_is_seeded():
    schedule = CurriculumSchedule(Curriculum(0.4, 10_000))
    env = StartGoalCurriculum(make_rl_env("lsd/Geometric2D-v0"), schedule)
    diameter = goal_space_diameter(env.observation_space["achieved_goal"])
    assert diameter == pytest.approx(math.sqrt(2))
    limit = 0.4 * diameter
    first = env.reset(seed=11)
    assert first[1]["curriculum_limit"] == pytest.approx(limit) and first[1]["curriculum_within"]
    distances = [_start_goal_distance(env)]
    for _ in range(15):  # later resets continue the wrapper's own seeded stream
        obs, info = env.reset()
        assert info["curriculum_within"] and info["curriculum_draws"] >= 1
        distances.append(_start_goal_distance(env))
    assert max(distances) <= limit + 1e-9
    again = StartGoalCurriculum(make_rl_env("lsd/Geometric2D-v0"), schedule)
    np.testing.assert_array_equal(again.reset(seed=11)[0]["desired_goal"], first[0]["desired_goal"])
    schedule.steps_done = 10_000
    obs, info = env.reset(seed=11)
    assert info["curriculum_limit"] == math.inf and info["curriculum_draws"] == 1


def test_without_a_problem_within_the_nearest_drawn_is_kept():
    schedule = CurriculumSchedule(Curriculum(0.01, 10_000, max_draws=6))  # Geometric2D keeps start and goal apart
    env = StartGoalCurriculum(make_rl_env("lsd/Geometric2D-v0"), schedule)
    obs, info = env.reset(seed=5)
    assert not info["curriculum_within"] and info["curriculum_draws"] == 6
    kept = _start_goal_distance(env)
    rng = np.random.default_rng(5)
    plain = make_rl_env("lsd/Geometric2D-v0")
    drawn = []
    for _ in range(6):
        plain.reset(seed=int(rng.integers(2**31)))
        drawn.append(_start_goal_distance(plain))
    assert kept == pytest.approx(min(drawn), abs=1e-12)


def test_the_wrapper_refuses_an_env_without_goal_entries():
    with pytest.raises(InvalidInput, match="achieved_goal"):
        StartGoalCurriculum(gym.make("CartPole-v1"), CurriculumSchedule(Curriculum(0.5, 10)))


def test_the_batched_env_resets_within_the_limit():
    schedule = CurriculumSchedule(Curriculum(0.45, 10_000))
    venv = BoxWorldVecEnv(6, "lsd/Geometric2D-v0", curriculum=schedule)
    venv.seed(3)
    venv.reset()
    limit = 0.45 * math.sqrt(2)
    for _ in range(3):
        for i in range(venv.num_envs):
            venv._reset_slot(i)  # what an ended episode does
        gaps = np.linalg.norm(venv.state - venv.center, axis=1)
        assert np.all(gaps <= limit + 1e-9)
        starts = np.array([env.problem.start for env in venv.envs])
        np.testing.assert_allclose(starts, venv.state)
    with pytest.raises(InvalidInput, match="curriculum"):
        BoxWorldVecEnv(2, "lsd/Geometric2D-v0", curriculum={"start": 0.5})


def test_config_validates_and_records_the_curriculum():
    cfg = RLConfig(env_id="lsd/Geometric2D-v0", algo="ppo", curriculum={"start": 0.5, "steps": 100})
    assert cfg.curriculum == {"start": 0.5, "steps": 100, "max_draws": 50}
    assert cfg.record()["curriculum"] == cfg.curriculum
    assert "curriculum" not in RLConfig(env_id="lsd/Geometric2D-v0").record()  # older run records read the same
    for bad in ({"start": 0.5}, {"start": 0.5, "steps": 10, "speed": 1}, [0.5, 10], {"start": 2, "steps": 10}):
        with pytest.raises(InvalidInput, match="curriculum"):
            RLConfig(env_id="lsd/Geometric2D-v0", curriculum=bad)


def test_cli_refuses_a_malformed_curriculum(tmp_path, capsys):
    assert main(["rl", "train", "--env", "lsd/Geometric2D-v0", "--steps", "10", "--out", str(tmp_path / "r"),
                 "--curriculum", "half:10"]) == 2
    assert "--curriculum: expected START:STEPS" in capsys.readouterr().err


@pytest.mark.slow
def test_tiny_ppo_with_a_curriculum_trains_and_records_it(tmp_path):
    run = tmp_path / "run"
    ppo = {"n_steps": 32, "batch_size": 64, "n_epochs": 1, "net_arch": [16]}
    assert main(["rl", "train", "--env", "lsd/Geometric2D-v0", "--algo", "ppo", "--vec-env", "batched",
                 "--n-envs", "4", "--steps", "256", "--out", str(run), "--eval-every", "128", "--eval-episodes", "2",
                 "--algo-kwargs", json.dumps(ppo), "--curriculum", "0.4:200", "--quiet"]) == 0
    assert json.loads((run / "run.json").read_text())["curriculum"] == {"start": 0.4, "steps": 200, "max_draws": 50}
    assert json.loads((run / "config.json").read_text())["curriculum"]["steps"] == 200
    single = tmp_path / "single"
    assert main(["rl", "train", "--env", "lsd/NarrowGap2D-v0", "--algo", "ppo", "--n-envs", "2", "--steps", "128",
                 "--out", str(single), "--eval-every", "128", "--eval-episodes", "2",
                 "--algo-kwargs", json.dumps(ppo), "--curriculum", "0.5:1000", "--quiet"]) == 0

"""The bad-input defects of the December pass (shared/reports/bad-input-2026-12.md), each kept fixed.

Every case ends in exit 0 with a correct result or exit 2 with a message naming
the field, what was expected and what was given — never a traceback.
"""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest

import lsd_envs  # noqa: F401
from lsd_envs.worlds.problem_io import problem_from_dict
from planners.core.files import atomic_write_bytes
from planners.core.goal import BallGoal
from planners.errors import InvalidInput, ProblemFileError

ROOT_ONLY_SKIP = pytest.mark.skipif(os.geteuid() == 0, reason="root ignores permission bits")


# ------------------------------------------------------------------ D4: output paths, checked before the work
def test_plot_into_a_missing_folder_is_refused_before_planning(lsd, problem_file, tmp_path):
    status, err = lsd("plan", "--problem", problem_file(), "--plot", tmp_path / "nodir" / "x.png")
    assert status == 2 and "--plot: expected a file in an existing folder" in err


def test_plot_with_an_unknown_format_is_refused(lsd, problem_file, tmp_path):
    status, err = lsd("plan", "--problem", problem_file(), "--plot", tmp_path / "x.foo")
    assert status == 2 and "--plot: expected a file name ending in one of" in err and ".png" in err


def test_plot_onto_a_folder_is_refused(lsd, problem_file, tmp_path):
    status, err = lsd("plan", "--problem", problem_file(), "--plot", tmp_path)
    assert status == 2 and "not a folder" in err
    assert not (tmp_path.parent / f"{tmp_path.name}.png").exists()


def test_problem_onto_a_folder_is_refused(lsd, tmp_path):
    status, err = lsd("problem", "--env", "lsd/Geometric2D-v0", "--seed", 0, "-o", tmp_path)
    assert status == 2 and "--out: expected a file path (not a folder)" in err


def test_outputs_that_are_files_where_folders_are_needed_are_refused(lsd, problem_file, tmp_path):
    afile = problem_file()
    for args in (["generate", "--env", "lsd/Geometric2D-v0", "--problems", 1, "--out", afile],
                 ["evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform", "--out", afile],
                 ["train", "--env", "lsd/Geometric2D-v0", "--data", tmp_path, "--out", afile],
                 ["demo", "--out", afile]):
        status, err = lsd(*args)
        assert status == 2 and "--out: expected a folder" in err, (args, err)


@ROOT_ONLY_SKIP
def test_unwritable_folders_are_refused(lsd, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    status, err = lsd("generate", "--env", "lsd/Geometric2D-v0", "--problems", 1, "--out", ro / "ds")
    assert status == 2 and "not writable" in err


def test_a_full_disk_is_an_exit_2_message(lsd, problem_file, tmp_path, monkeypatch):
    import lsd.cli.problem as cli_problem

    def full(path, data):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(cli_problem, "write_json_atomic", full)
    status, err = lsd("problem", "--env", "lsd/Geometric2D-v0", "--seed", 0, "-o", tmp_path / "p.json")
    assert status == 2 and "No space left on device" in err and "Traceback" not in err


# ------------------------------------------------------------------ D15: writes go where they are asked
def test_a_symlink_is_written_through(tmp_path):
    target, link = tmp_path / "target.json", tmp_path / "link.json"
    target.write_text("old")
    link.symlink_to(target)
    atomic_write_bytes(link, b"new")
    assert link.is_symlink() and target.read_text() == "new"


def test_a_fifo_is_never_replaced(lsd, tmp_path):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    status, err = lsd("problem", "--env", "lsd/Geometric2D-v0", "--seed", 0, "-o", fifo)
    assert status == 2 and "FIFO" in err
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    with pytest.raises(InvalidInput, match="never replaced"):
        atomic_write_bytes(fifo, b"x")


# ------------------------------------------------------------------ D5, D12, D13: problem files
@pytest.mark.parametrize("changes, field", [
    ({"goal_radius": 1e200}, "goal_radius"),
    ({"goal_radius": 10**400}, "goal_radius"),
    ({"bounds": [[-1e300, -1e300], [1e300, 1e300]]}, "bounds"),
    ({"start": ["0.1", "0.1"]}, "start"),
    ({"start": [True, False]}, "start"),
    ({"bounds": [[False, False], [True, True]]}, "bounds"),
    ({"boxes": [[["0.4", "0.4"], ["0.6", "0.6"]]]}, "boxes[0]"),
    ({"bounds": [[0, 0], [1e-300, 1e-300]], "boxes": [], "start": [0, 0], "goal": [1e-300, 1e-300],
      "goal_radius": 1e-301}, "bounds"),
])
def test_values_that_overflow_or_are_not_numbers_are_refused(lsd, problem_file, changes, field):
    status, err = lsd("plan", "--problem", problem_file(**changes), "--samples", 100)
    assert status == 2 and f": {field}: expected" in err, err


def test_a_huge_integer_literal_is_refused_not_overflowing(lsd, problem_file):
    text = json.dumps(README_WITH_PLACEHOLDER).replace('"RADIUS"', "1" + "0" * 400)
    status, err = lsd("plan", "--problem", problem_file(text=text))
    assert status == 2 and "goal_radius: expected" in err


README_WITH_PLACEHOLDER = {"dim": 2, "bounds": [[0, 0], [1, 1]], "boxes": [], "start": [0.1, 0.1],
                           "goal": [0.9, 0.9], "goal_radius": "RADIUS"}


def test_a_non_utf8_file_is_refused(lsd, tmp_path):
    path = tmp_path / "latin1.json"
    path.write_bytes(b'{"dim": 2, "name": "caf\xe9"}')
    status, err = lsd("plan", "--problem", path)
    assert status == 2 and "file: expected UTF-8 text, got 'byte 0xe9 at offset 23'" in err


def test_the_goal_ball_is_exact_at_extreme_scales():
    tiny = BallGoal([1e-300, 1e-300], 1e-301)
    assert not tiny.contains(np.zeros((1, 2)))[0]  # 1.4e-300 away: outside (the squares underflow to 0)
    big = BallGoal([0.0, 0.0], 1e200)
    assert big.contains(np.array([[1e199, 0.0]]))[0]  # inside (the squares overflow to inf)


def test_problem_dict_validation_names_the_field():
    with pytest.raises(ProblemFileError, match="start: expected a list of 2 numbers"):
        problem_from_dict({"dim": 2, "bounds": [[0, 0], [1, 1]], "boxes": [], "start": ["a", 0.1],
                           "goal": [0.9, 0.9], "goal_radius": 0.05})


# ------------------------------------------------------------------ D11: a resolution that makes every problem unsolvable
RESOLUTION_BOUNDS = "resolution: expected a number in [0.0001,"


@pytest.mark.parametrize("env_id, resolution, message", [
    ("lsd/NarrowPassage-v0", 1e9, "resolution: expected a number of at most 1e+06"),
    ("lsd/NarrowPassage-v0", 0.1, RESOLUTION_BOUNDS), ("lsd/MazeLow-v0", 0.6, RESOLUTION_BOUNDS),
    ("lsd/NarrowPassage-v0", 1e-7, RESOLUTION_BOUNDS)])
def test_a_resolution_outside_the_worlds_bounds_is_refused(lsd, tmp_path, env_id, resolution, message):
    path = tmp_path / "p.json"
    assert lsd("problem", "--env", env_id, "--seed", 0, "-o", path)[0] == 0
    data = json.loads(path.read_text())
    data["resolution"] = resolution
    path.write_text(json.dumps(data))
    status, err = lsd("plan", "--problem", path, "--samples", 50)
    assert status == 2 and message in err, err


# ------------------------------------------------------------------ D9: generate / train arguments
def test_unknown_env_kwargs_are_listed(lsd, tmp_path):
    status, err = lsd("generate", "--env", "lsd/Geometric2D-v0", "--problems", 2, "--out", tmp_path / "g",
                      "--env-kwargs", '{"foo": 1}')
    assert status == 2 and "--env-kwargs: expected keyword arguments of lsd/Geometric2D-v0" in err and "foo" in err


@pytest.mark.parametrize("command", ["plan", "train"])
def test_seeds_beyond_2_63_are_refused(lsd, problem_file, tmp_path, command):
    big = 2**70
    args = (["plan", "--problem", problem_file(), "--seed", big] if command == "plan" else
            ["train", "--env", "lsd/Geometric2D-v0", "--data", tmp_path, "--out", tmp_path / "m", "--seed", big])
    status, err = lsd(*args)
    assert status == 2 and "--seed: expected an integer in [0, 2**63)" in err, err


# ------------------------------------------------------------------ D16: shards of unknown settings are never deleted silently
def test_shards_without_a_manifest_are_kept_unless_overwrite(lsd, tmp_path):
    out = tmp_path / "g"
    base = ["generate", "--env", "lsd/Geometric2D-v0", "--problems", 4, "--shard-size", 2, "--samples", 200,
            "--runs", 1, "--states-per-problem", 3, "--workers", 1, "--no-progress", "--out", out]
    assert lsd(*base)[0] == 0
    (out / "manifest.json").unlink()
    before = {p.name: p.read_bytes() for p in out.glob("shard-*.npz")}
    status, err = lsd(*base)
    assert status == 2 and "2 shard files" in err and "--overwrite" in err
    assert {p.name: p.read_bytes() for p in out.glob("shard-*.npz")} == before
    assert lsd(*base, "--overwrite")[0] == 0


# ------------------------------------------------------------------ D14: messages point at the real cause, in CLI terms
def test_config_errors_name_the_flag(lsd, tmp_path):
    status, err = lsd("evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform", "--samples", "0",
                      "--out", tmp_path / "e")
    assert status == 2 and "--samples: expected positive integers" in err
    status, err = lsd("generate", "--env", "lsd/Nope-v0", "--problems", 1, "--out", tmp_path / "g")
    assert status == 2 and "--env: expected one of" in err


def test_the_all_extra_includes_tensorboard():
    import tomllib
    from pathlib import Path

    project = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())["project"]
    assert "tensorboard" in project["optional-dependencies"]["all"][0]


# ------------------------------------------------------------------ D17: Gymnasium 1.4's checker after a failed first reset
def test_a_failed_first_reset_leaves_the_env_usable():
    import gymnasium as gym

    env = gym.make("lsd/Geometric2D-v0")
    with pytest.raises(ProblemFileError):
        env.reset(options={"problem": {"dim": 2}})
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)


def test_the_upstream_checker_bug_is_still_there_without_the_workaround():
    """Pins what users of a bare env see (Gymnasium 1.4); when this fails upstream is fixed and the workaround can go."""
    import gymnasium as gym
    from gymnasium.wrappers import PassiveEnvChecker

    env = PassiveEnvChecker(gym.make("lsd/Geometric2D-v0").unwrapped)
    with pytest.raises(ProblemFileError):
        env.reset(options={"problem": {"dim": 2}})
    env.reset(seed=0)
    with pytest.raises(TypeError, match="NoneType"):
        env.step(env.action_space.sample())


# ------------------------------------------------------------------ D10: env constructors and reset options
@pytest.mark.parametrize("env_id, kwargs, field", [
    ("lsd/Geometric2D-v0", {"dt": -0.05}, "dt"), ("lsd/Geometric2D-v0", {"dt": 0}, "dt"),
    ("lsd/Geometric2D-v0", {"max_speed": float("nan")}, "max_speed"),
    ("lsd/Geometric2D-v0", {"max_speed": -1}, "max_speed"),
    ("lsd/Geometric2D-v0", {"collision_penalty": float("nan")}, "collision_penalty"),
    ("lsd/Geometric2D-v0", {"grid_cells": 0}, "grid_cells"), ("lsd/Geometric2D-v0", {"grid_cells": -3}, "grid_cells"),
    ("lsd/Geometric2D-v0", {"n_obstacles": -1}, "n_obstacles"),
    ("lsd/Geometric2D-v0", {"n_obstacles": 2.5}, "n_obstacles"),
    ("lsd/Geometric2D-v0", {"side_range": 0.1}, "side_range"),
    ("lsd/Geometric2D-v0", {"dim": 10}, "grid_cells"),
    ("lsd/NarrowPassage-v0", {"goal_tolerance": [0.1, 0.1]}, "goal_tolerance"),
])
def test_env_arguments_are_validated(env_id, kwargs, field):
    import gymnasium as gym

    with pytest.raises(InvalidInput, match=rf"^{field}: expected"):
        gym.make(env_id, **kwargs).reset(seed=0)


def test_a_resolution_that_closes_the_passages_is_refused_by_the_env():
    import gymnasium as gym

    with pytest.raises(InvalidInput, match="resolution: expected a number in"):
        gym.make("lsd/NarrowPassage-v0", resolution=0.5).reset(seed=0)


def test_reset_refuses_a_problem_outside_the_observation_space():
    import gymnasium as gym

    env = gym.make("lsd/Geometric2D-v0")
    problem = {"dim": 2, "bounds": [[0, 0], [2, 2]], "boxes": [[[0.4, 0.4], [0.6, 0.6]]] * 10, "start": [1.5, 1.5],
               "goal": [1.9, 0.1], "goal_radius": 0.05}
    with pytest.raises(InvalidInput, match="observation space"):
        env.reset(options={"problem": problem})
    with pytest.raises(InvalidInput, match="options: expected a dict"):
        env.reset(options="problem")


def test_an_object_action_is_an_input_error():
    import gymnasium as gym

    env = gym.make("lsd/Geometric2D-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(InvalidInput, match="action"):
        env.step(np.array([object(), object()]))

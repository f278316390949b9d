"""D3: work that cannot fit in memory is refused up front, with the parameter, the estimate and the limit;
where pieces can bound the memory instead (motion checks at a fine resolution), they do."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from lsd_envs.envs.geometric import GeometricEnv
from planners.core import memory
from planners.core.boxes import BoxObstacles
from planners.core.connection import StraightLine
from planners.core.goal import BallGoal
from planners.core.motion import DiscreteMotionValidator
from planners.core.problem import PlanningProblem
from planners.core.space import BoxStateSpace
from planners.errors import InvalidInput, MemoryLimitExceeded, ModelFileError
from planners.fmt import FMTStar
from planners.registry import PLANNERS
from tests.planners.small_problems import double_integrator_problem, one_box

torch = pytest.importorskip("torch")
from wrappers.learning.cvae import CVAE  # noqa: E402
from wrappers.learning.model_io import load_model, save_model  # noqa: E402
from wrappers.learning.training import TrainConfig  # noqa: E402

CLI_ENV = {k: v for k, v in os.environ.items() if k != memory.ENV_VAR}


def lsd(*args, timeout=60, cwd=None):
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "lsd", *map(str, args)], capture_output=True, text=True,
                         timeout=timeout, env=CLI_ENV, cwd=cwd)
    return out.returncode, out.stdout, out.stderr, time.perf_counter() - t0


@pytest.fixture(scope="module")
def geo2d(tmp_path_factory):
    path = tmp_path_factory.mktemp("problems") / "geo2d.json"
    status, _, err, _ = lsd("problem", "--env", "lsd/Geometric2D-v0", "--seed", "0", "-o", path)
    assert status == 0, err
    return path


def test_sizes_parse_and_bad_sizes_are_refused():
    assert memory.parse_bytes("4G") == 4 * 2**30
    assert memory.parse_bytes("1.5GiB") == 3 * 2**29
    assert memory.parse_bytes("512m") == 512 * 2**20
    for bad in ("", "4X", "-1G", "0", True, "nan"):
        with pytest.raises(InvalidInput):
            memory.parse_bytes(bad)


def test_limit_comes_from_the_argument_then_the_environment_then_memavailable(monkeypatch):
    monkeypatch.setenv(memory.ENV_VAR, "2G")
    assert memory.memory_limit("1G") == (2**30, "max_memory")
    assert memory.memory_limit() == (2**31, "--max-memory")
    monkeypatch.delenv(memory.ENV_VAR)
    limit, source = memory.memory_limit()
    assert source == "MemAvailable" and (limit is None or limit > 0)


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_every_planner_refuses_huge_n_before_allocating(name):
    planner = PLANNERS[name](one_box(), seed=0, max_memory="2G")
    t0 = time.perf_counter()
    with pytest.raises(MemoryLimitExceeded) as err:
        planner.solve(n_samples=10**9)
    assert time.perf_counter() - t0 < 5.0
    assert err.value.field == "n_samples" and err.value.limit == 2 * 2**30 and err.value.estimate > 2 * 2**30
    assert "n_samples: expected a job that fits in memory" in str(err.value) and "GiB" in str(err.value)
    assert planner.solve(n_samples=200).n_samples == 200  # a job that fits runs


def test_estimates_follow_the_graph_and_the_double_integrator_is_probed(monkeypatch):
    """The estimate tracks the graph actually built (within a factor of 2), in 2-D and for the double integrator."""
    monkeypatch.setattr("planners.base.PROBE_ABOVE_EDGES", 0)
    for problem, n in ((one_box(), 20_000), (double_integrator_problem(), 3_000)):
        planner = FMTStar(problem, seed=0)
        estimate = planner.memory_estimate(n)
        edges = planner.solve(n_samples=n).info["n_edges"]
        per_edge = (estimate - (n + 2) * (8.0 * 4 * problem.dim + 128)) / 80.0
        assert 0.5 * edges <= per_edge <= 2.5 * edges, (per_edge, edges)


def test_cli_plan_refuses_1e8_samples_at_once(geo2d):
    status, _, err, seconds = lsd("plan", "--problem", geo2d, "--samples", 100_000_000)
    assert status == 2 and seconds < 30, err
    assert "--samples: expected a job that fits in memory" in err and "MemAvailable" in err
    assert "Traceback" not in err


def test_cli_max_memory(geo2d):
    status, _, err, _ = lsd("plan", "--problem", geo2d, "--samples", 100_000, "--max-memory", "64M")
    assert status == 2 and "limit is 64.0 MiB from --max-memory" in err, err
    status, out, err, _ = lsd("plan", "--problem", geo2d, "--samples", 500, "--max-memory", "64M")
    assert status == 0 and out.startswith("solved"), err
    status, _, err, _ = lsd("plan", "--problem", geo2d, "--max-memory", "lots")
    assert status == 2 and "--max-memory: expected a memory size" in err


def test_cli_3e6_samples_with_a_time_limit_is_refused_or_stopped(geo2d):
    status, out, err, _ = lsd("plan", "--problem", geo2d, "--samples", 3_000_000, "--time-limit", 1, "--json",
                              "--max-memory", "6G", timeout=120)
    assert "MemoryError" not in err and "Traceback" not in err
    if status == 0:
        assert json.loads(out)["time_s"] <= 1.15
    else:
        assert status == 2 and "--samples: expected a job that fits in memory" in err


def test_cli_evaluate_refuses_1e8_samples_before_writing(tmp_path):
    out = tmp_path / "ev"
    status, _, err, seconds = lsd("evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform", "--samples",
                                  100_000_000, "--problems", 1, "--out", out, "--quiet", timeout=120)
    assert status == 2 and seconds < 60, err
    assert "--samples: expected a job that fits in memory" in err
    assert not (out / "eval_config.json").exists()


def test_fine_resolution_is_checked_in_pieces_with_bounded_memory(monkeypatch):
    """A user's problem with a 1e-6 motion-check resolution: pieces of MAX_CHECK_STATES states, same answers."""
    space = BoxStateSpace([0, 0], [1, 1])
    boxes = BoxObstacles([[0.4, 0.0]], [[0.6, 0.8]])
    problem = PlanningProblem(space, boxes.is_valid, DiscreteMotionValidator(boxes.is_valid, StraightLine(2), 1e-6),
                              StraightLine(2), [0.1, 0.1], BallGoal(np.array([0.9, 0.1]), 0.05))
    a = np.array([[0.1, 0.1], [0.1, 0.9], [0.05, 0.5]])
    b = np.array([[0.9, 0.1], [0.9, 0.9], [0.3, 0.5]])
    sizes = []
    real = problem.validity

    def spy(states):
        sizes.append(len(states))
        return real(states)

    problem.motion.is_valid = spy
    assert problem.check_motions(a, b).tolist() == [False, True, True]
    assert max(sizes) <= 1 << 20
    result = FMTStar(problem, seed=0).solve(n_samples=100, time_limit=1.0)
    assert result.time_s <= 1.15


def test_a_trajectory_too_long_to_check_is_refused_naming_the_resolution():
    check = DiscreteMotionValidator(lambda x: np.ones(len(x), bool), StraightLine(2), 1e-15)
    with pytest.raises(MemoryLimitExceeded) as err:
        check.check_motions([[0.0, 0.0]], [[1.0, 1.0]])
    assert err.value.field == "resolution"


def test_model_config_with_huge_widths_is_refused_before_allocating(tmp_path):
    with pytest.raises(MemoryLimitExceeded) as err:
        CVAE(x_dim=2, y_dim=1, hidden=(10**6, 10**6))
    assert err.value.field == "hidden"
    save_model(CVAE(x_dim=2, y_dim=1, latent_dim=2, hidden=(4,)), tmp_path / "m")
    cfg = json.loads((tmp_path / "m" / "config.json").read_text())
    cfg["architecture"]["hidden"] = [1000000, 1000000]
    (tmp_path / "m" / "config.json").write_text(json.dumps(cfg))
    t0 = time.perf_counter()
    with pytest.raises(ModelFileError, match="fits in memory"):
        load_model(tmp_path / "m")
    assert time.perf_counter() - t0 < 5.0


def test_training_widths_and_batch_size_are_refused_from_the_config(monkeypatch):
    monkeypatch.setenv(memory.ENV_VAR, "8G")
    with pytest.raises(MemoryLimitExceeded) as err:
        TrainConfig(hidden=(10**6, 10**6))
    assert err.value.field == "hidden"
    with pytest.raises(MemoryLimitExceeded) as err:
        TrainConfig(batch_size=10**7)
    assert err.value.field == "batch_size"
    TrainConfig(batch_size=256, hidden=(512, 512))


@pytest.mark.parametrize("flags, shown", [(["--hidden", "1000000,1000000"], "--hidden"),
                                          (["--batch-size", "10000000"], "--batch-size")])
def test_cli_train_refuses_huge_widths_and_batches(tmp_path, flags, shown):
    status, _, err, _ = lsd("train", "--env", "lsd/Geometric2D-v0", "--data", tmp_path / "none", "--out",
                            tmp_path / "m", "--steps", 5, *flags, "--max-memory", "8G")
    assert status == 2 and f"{shown}: expected a job that fits in memory" in err, err


def test_geometric_env_refuses_a_grid_that_cannot_fit():
    with pytest.raises(InvalidInput, match="GiB"):
        GeometricEnv(dim=10)


def test_cli_generate_refuses_1e8_samples_before_writing(tmp_path):
    out = tmp_path / "g"
    run = subprocess.run([sys.executable, "-m", "lsd", "generate", "--env", "lsd/Geometric2D-v0", "--problems", "2",
                          "--samples", "100000000", "--out", str(out), "--workers", "1", "--no-progress"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and "--samples" in run.stderr and "memory" in run.stderr, run.stderr
    assert not out.exists()

"""Bottleneck targets (`lsd generate --phases bottleneck`): the K least-clearance states of 4K even candidates."""

import copy
import json

import numpy as np
import pytest

from lsd.clearance import state_clearance
from lsd.cli import main
from lsd.dataset_format import MANIFEST, load_shard
from lsd.demonstrations import BOTTLENECK_CANDIDATES, demonstration_states
from lsd.generate import GenerateConfig, generate_dataset
from lsd_envs.registration import make_env
from planners.core import box_world_problem
from planners.errors import DatasetError, InvalidInput

ENV = "lsd/Geometric2D-v1"
RUN = ["--samples", "300", "--runs", "1", "--workers", "1", "--no-progress"]


def fine_clearance(problem, x: np.ndarray, directions: int = 720, iterations: int = 30) -> np.ndarray:
    """Each state's clearance by bisection on the radius of a ring of ``directions`` points that must all be valid:
    the problem's own validity check, not the box distances (at least the exact clearance: a ring can slip past a
    box's corner by a little)."""
    angle = np.linspace(0.0, 2 * np.pi, directions, endpoint=False)
    ring = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    lo, hi = np.zeros(len(x)), np.full(len(x), 1.5)
    for _ in range(iterations):
        mid = (lo + hi) / 2
        pts = x[:, None, :] + mid[:, None, None] * ring[None]
        ok = problem.is_valid(pts.reshape(-1, 2)).reshape(len(x), directions).all(axis=1)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return lo


@pytest.fixture
def corridor():
    """Two boxes leave a 0.1-wide gap at x = 0.5; the path runs straight through it."""
    boxes = [([0.45, 0.0], [0.55, 0.45]), ([0.45, 0.55], [0.55, 1.0])]
    return box_world_problem(([0, 0], [1, 1]), boxes, [0.1, 0.5], [0.9, 0.5], 0.05)


def test_bottleneck_keeps_the_least_clearance_candidates(corridor):
    path = np.array([[0.1, 0.5], [0.9, 0.5]])
    k = 6
    x, phase, how = demonstration_states(corridor, path, k, phases="bottleneck")
    cand, cphase, _ = demonstration_states(corridor, path, BOTTLENECK_CANDIDATES * k)
    assert how == "arc_length" and x.shape == (k, 2) and np.all(np.diff(phase) > 0)  # phase order
    fine = fine_clearance(corridor, cand)
    kept = np.isin(cphase, phase)
    assert kept.sum() == k and np.allclose(cand[kept], x, atol=1e-12)
    assert fine[kept].max() <= fine[~kept].min() + 1e-6  # the kept ones are the tightest, by the finer check
    assert np.all(np.abs(x[:, 0] - 0.5) < 0.1)  # all in or at the gap: the plan's bottleneck
    exact = state_clearance(corridor, cand)
    assert np.all(fine >= exact - 1e-6) and np.allclose(exact, fine, atol=5e-4)  # the ring may slip past a corner


def test_clearance_probe_bounds_the_exact_clearance_for_worlds_without_boxes(corridor):
    probed = copy.copy(corridor)
    probed.boxes = None  # the same validity, no box list: the probe path
    rng = np.random.default_rng(0)
    x = rng.random((400, 2))
    x = x[corridor.is_valid(x)]
    exact = fine_clearance(corridor, x)
    steps = 64
    got = state_clearance(probed, x, probe_steps=steps)
    step = 0.25 / steps
    assert np.all(got >= exact - 1e-6)  # axis probes never find an obstacle nearer than the nearest one
    assert np.all(got <= 0.25)
    # where the nearest obstacle is a face or a wall straight along an axis (near the left wall, in the gap), the
    # probe is one step coarse
    xs = np.r_[np.linspace(0.05, 0.2, 7), np.linspace(0.46, 0.54, 9)]
    line = np.stack([xs, np.full(xs.size, 0.5)], axis=1)
    exact_line = fine_clearance(corridor, line)
    assert np.all(np.abs(state_clearance(probed, line, probe_steps=steps) - np.minimum(exact_line, 0.25)) <= step + 1e-6)
    assert state_clearance(probed, np.array([[0.5, 0.2]])).tolist() == [0.0]  # inside a box
    with pytest.raises(InvalidInput, match="states"):
        state_clearance(corridor, np.zeros((3, 3)))
    with pytest.raises(InvalidInput, match="probe_reach"):
        state_clearance(probed, x, probe_reach=0.0)


def test_cli_bottleneck_dataset_records_the_option_and_stores_the_tight_states(tmp_path):
    out, even = tmp_path / "bottleneck", tmp_path / "even"
    k = 8
    base = ["generate", "--env", ENV, "--problems", "3", "--states-per-problem", str(k), *RUN]
    assert main([*base, "--out", str(out), "--phases", "bottleneck"]) == 0
    assert main([*base, "--out", str(even)]) == 0
    manifest = json.loads((out / MANIFEST).read_text())
    st = manifest["settings"]
    assert (st["phases"], st["dependent"]) == ("bottleneck", 1)
    assert "least-clearance" in manifest["recipe"] and "phases bottleneck" in manifest["recipe"]
    assert "phases" not in json.loads((even / MANIFEST).read_text())["settings"]  # the default: settings as before
    b, e = load_shard(out / "shard-00000.npz"), load_shard(even / "shard-00000.npz")
    assert np.array_equal(b["paths"], e["paths"]) and np.array_equal(b["problem_cost"], e["problem_cost"])

    env, solved = make_env(ENV), 0
    for i, seed in enumerate(b["seeds"].tolist()):
        if not b["solved"][i]:
            continue
        solved += 1
        env.reset(seed=seed)
        problem = env.unwrapped.problem
        path = b["paths"][b["path_offsets"][i]:b["path_offsets"][i + 1]]
        x = b["x"][b["problem"] == seed].astype(np.float64)
        ex = e["x"][e["problem"] == seed].astype(np.float64)
        assert np.allclose(ex, demonstration_states(problem, path, k)[0], atol=1e-6)  # even: as always
        cand = demonstration_states(problem, path, BOTTLENECK_CANDIDATES * k)[0]
        fine = fine_clearance(problem, cand)
        assert x.shape == (k, 2)
        assert all(np.abs(cand - s).max(axis=1).min() < 1e-6 for s in x)  # each one of the candidates
        assert fine_clearance(problem, x).max() <= np.sort(fine)[k:].min() + 2e-6  # none looser than a dropped one
        assert fine_clearance(problem, x).mean() <= fine_clearance(problem, ex).mean() + 1e-9
        assert np.all(np.diff(b["phase"][b["problem"] == seed]) > 0)
    assert solved >= 2
    # the same seeds with the default placement are another dataset: refused as a resume
    with pytest.raises(DatasetError, match="phases: 'bottleneck' there, 'even' now"):
        generate_dataset(out, ENV, 3, n_samples=300, runs=1, states_per_problem=k, progress=False)


def test_bottleneck_refuses_dependent_sets_and_unplanned_sources(tmp_path, capsys):
    with pytest.raises(InvalidInput, match="phases: expected even or spread for dependent sets"):
        GenerateConfig(tmp_path / "a", ENV, 2, states_per_problem=6, dependent=3, phases="bottleneck")
    with pytest.raises(InvalidInput, match="phases: expected even or spread for source 'drivers'"):
        GenerateConfig(tmp_path / "b", "lsd/LaneChange-v0", 2, source="drivers", phases="bottleneck")
    assert main(["generate", "--env", ENV, "--problems", "2", "--out", str(tmp_path / "c"), "--dependent", "2",
                 "--states-per-problem", "4", "--phases", "bottleneck", *RUN]) == 2
    assert "lsd generate: error: --phases: expected even or spread for dependent sets" in capsys.readouterr().err

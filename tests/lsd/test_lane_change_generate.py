"""`lsd generate --source drivers`: the scripted lane-change drivers written in the house's dataset format,
byte-identical reruns, resume after an interruption, worker processes, the manifest's driver records, refusals."""

import json

import numpy as np
import pytest

from lsd.cli import main
from lsd.dataset_format import MANIFEST, load_dataset, load_shard
from lsd.drivers import drive, episode_states_at, lane_change_world
from lsd.generate import GenerateConfig, generate_dataset
from lsd_envs.worlds.lane_change import LaneChangeSpec
from planners.errors import DatasetError, InvalidInput

ENV = "lsd/LaneChange-v0"
#: 5 problems in shards of 3 + 2
TINY = dict(source="drivers", states_per_problem=6, shard_size=3, progress=False)


def shard_hashes(directory):
    manifest = json.loads((directory / MANIFEST).read_text())
    return [(s["file"], s["sha256"]) for s in manifest["shards"]]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("drivers")
    return out, generate_dataset(out, ENV, 5, **TINY)


def test_accepted_episodes_are_the_solved_problems_with_their_states_and_the_manifest_records_the_drivers(tiny):
    out, manifest = tiny
    x, y, meta = load_dataset(out)
    assert manifest["complete"] and manifest["settings"]["source"] == "drivers" and manifest["settings"]["runs"] == 1
    summary = manifest["drivers"]
    episodes = [e for s in manifest["shards"] for e in s["drivers"]]
    assert [e["seed"] for e in episodes] == list(range(5)) and summary["episodes"] == 5
    assert summary["accepted"] == manifest["counts"]["solved"] == sum(e["accepted"] for e in episodes)
    assert sum(summary["rejected"].values()) == 5 - summary["accepted"]
    assert set(manifest["unsolved_seeds"]) == {e["seed"] for e in episodes if not e["accepted"]}
    assert {"v0", "T_lc", "v_exit"} <= set(episodes[0]["params"]) and "T_lc" in summary["parameter_ranges"]
    assert x.shape == (6 * summary["accepted"], 12) and y.shape[1] == 16
    for seed in sorted(set(meta["problem"].tolist())):       # each problem's rows: the episode's states, exactly
        spec = lane_change_world(seed)
        ep = drive(spec, seed)
        rows = x[meta["problem"] == seed]
        want = episode_states_at(ep, np.linspace(0.0, 1.0, 6))
        assert np.array_equal(rows, want.astype(np.float32))
        assert np.allclose(want[[0, -1]], ep.states[[0, -1]], atol=1e-9)
        assert spec.to_problem().goal.contains_state(want[-1])
        assert np.array_equal(y[meta["problem"] == seed][0], spec.conditioning_vector().astype(np.float32))
    shard = load_shard(out / manifest["shards"][0]["file"])
    problem = LaneChangeSpec.from_dict(json.loads(str(shard["problems_json"][0])))
    assert np.array_equal(problem.start, lane_change_world(0).start)


def test_states_between_the_recorded_ones_lie_on_the_constant_jerk_steps():
    ep = drive(lane_change_world(0), 0)
    at = episode_states_at(ep, np.arange(len(ep.states) - 1) * 0.1 / ep.duration)   # the 10 Hz record's times
    assert np.allclose(at, ep.states[:-1], rtol=0, atol=1e-9)


def test_a_rerun_gives_the_same_bytes_workers_too_and_a_resume_equals_the_uninterrupted_run(tiny, tmp_path):
    ref, manifest = tiny
    again = generate_dataset(tmp_path / "again", ENV, 5, workers=2, **TINY)
    assert shard_hashes(tmp_path / "again") == shard_hashes(ref)
    assert again["dataset_sha256"] == manifest["dataset_sha256"] and again["drivers"] == manifest["drivers"]

    def stop(entry):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        generate_dataset(tmp_path / "resumed", ENV, 5, on_shard=stop, **TINY)
    assert len(json.loads((tmp_path / "resumed" / MANIFEST).read_text())["shards"]) == 1
    seen = []
    resumed = generate_dataset(tmp_path / "resumed", ENV, 5, on_shard=seen.append, **TINY)
    assert [e["index"] for e in seen] == [1] and shard_hashes(tmp_path / "resumed") == shard_hashes(ref)
    assert resumed["drivers"] == manifest["drivers"]
    with pytest.raises(DatasetError, match="source"):                 # the planner's settings against it
        generate_dataset(tmp_path / "resumed", ENV, 5, states_per_problem=6, shard_size=3, progress=False)


def test_the_cli_spelling_and_dependent_sets(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["generate", "--env", ENV, "--source", "drivers", "--problems", "2", "--out", str(out),
                 "--states-per-problem", "6", "--dependent", "3", "--phases", "spread", "--workers", "1",
                 "--no-progress"]) == 0
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["settings"]["dependent"] == 3 and "lsd.drivers" in manifest["recipe"]
    x, _, meta = load_dataset(out)
    assert np.allclose(meta["phase"][:6], [1 / 12, 5 / 12, 3 / 4, 1 / 4, 7 / 12, 11 / 12], atol=1e-6)   # 2 sets of 3
    assert x.shape[0] == 6 * manifest["counts"]["solved"]


@pytest.mark.parametrize("kwargs, field", [
    ({"env_id": "lsd/Geometric2D-v0"}, "env_id"),
    ({"sampler": "hybrid"}, "sampler"),
    ({"runs": 2}, "runs"),
    ({"source": "humans"}, "source"),
])
def test_refusals_name_the_field(tmp_path, kwargs, field):
    args = {"out": tmp_path, "env_id": ENV, "n_problems": 2, "source": "drivers", **kwargs}
    with pytest.raises(InvalidInput) as err:
        GenerateConfig(**args)
    assert err.value.field == field


def test_the_default_source_is_the_planner(tmp_path):
    assert GenerateConfig(tmp_path, ENV, 2).source == "planner"

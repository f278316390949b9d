"""lsd select: a grid of (β, latent size) trained, judged by validation planning, the best chosen and kept."""

from __future__ import annotations

import json
import math
import os

import pytest

pytest.importorskip("torch")

from lsd.cli import main  # noqa: E402
from lsd.recipe_selection import SELECTION_FILE, SelectConfig  # noqa: E402
from planners.errors import InvalidInput  # noqa: E402

ENV = "lsd/Geometric2D-v0"


def _select(data, out, *extra):
    return main(["select", "--env", ENV, "--data", str(data), "--out", str(out), "--betas", "1e-3,1e-2",
                 "--latents", "3", "--steps", "300", "--hidden", "16", "--log-every", "100",
                 "--checkpoint-every", "100", "--threads", "1", "--problems", "5", "--large-budget", "500",
                 "--quiet", *extra])


@pytest.fixture(scope="module")
def selection(tmp_path_factory):
    root = tmp_path_factory.mktemp("select")
    data = root / "data"
    assert main(["generate", "--env", ENV, "--problems", "8", "--samples", "300", "--runs", "1",
                 "--states-per-problem", "6", "--out", str(data), "--no-progress"]) == 0
    out = root / "sel"
    assert _select(data, out) == 0
    return data, out


def test_selection_records_every_candidate_and_chooses_the_argmax(selection):
    data, out = selection
    doc = json.loads((out / SELECTION_FILE).read_text())
    entries = doc["candidates"]
    assert [e["name"] for e in entries] == ["beta0.001-latent3", "beta0.01-latent3"]
    assert [(e["beta"], e["latent_dim"]) for e in entries] == [(1e-3, 3), (1e-2, 3)]
    for e in entries:
        assert 0 <= e["within_5pct"] <= 1 and 0 <= e["solved"] <= 1
        assert e["within_5pct"] <= e["solved"]  # an unsolved problem is never within 5%
        assert e["held_out_loss"] is not None and math.isfinite(e["held_out_loss"])
        assert e["trained_now"]
    best = max(e["within_5pct"] for e in entries)
    chosen = next(e for e in entries if e["name"] == doc["chosen"]["name"])
    assert chosen["within_5pct"] == best
    tied = [e for e in entries if e["within_5pct"] == best]
    assert chosen["solved"] == max(e["solved"] for e in tied)
    assert doc["validation_seeds"] == [50000, 50004] and doc["problems"] == 5 and doc["budget"] == 200
    assert doc["reference"] == {"uniform_budget": 500}
    # the chosen folder is the chosen model: the same weights, no checkpoints
    model = out / "candidates" / chosen["name"] / "model"
    assert (out / "chosen" / "model.safetensors").read_bytes() == (model / "model.safetensors").read_bytes()
    assert not (out / "chosen" / "checkpoints").exists()
    # the scores are recomputed independently from the evaluations' results.csv
    import csv

    def best_costs(path, budget=None):
        costs = {}
        with open(path) as f:
            for r in csv.DictReader(f):
                if budget is None or int(r["n_samples"]) == budget:
                    c = float(r["cost"]) if r["success"] == "True" else math.inf
                    costs[int(r["seed"])] = min(costs.get(int(r["seed"]), math.inf), c)
        return costs

    ref = best_costs(out / "uniform" / "results.csv", 500)
    assert all(math.isfinite(v) for v in ref.values()) and doc["reference_stand_ins"] == 0
    for e in entries:
        got = best_costs(out / "candidates" / e["name"] / "eval" / "results.csv")
        assert e["within_5pct"] == sum(got[s] <= 1.05 * ref[s] for s in ref) / len(ref)
        assert e["solved"] == sum(math.isfinite(got[s]) for s in ref) / len(ref)
    uniform_n = best_costs(out / "uniform" / "results.csv", 200)
    assert doc["uniform"]["within_5pct"] == sum(uniform_n[s] <= 1.05 * ref[s] for s in ref) / len(ref)


def test_a_rerun_keeps_finished_candidates(selection, capsys):
    data, out = selection
    stamps = {p: os.stat(p).st_mtime_ns for p in (out / "candidates").glob("*/model/model.safetensors")}
    before = json.loads((out / SELECTION_FILE).read_text())
    assert _select(data, out) == 0
    assert "(kept)" in capsys.readouterr().out
    after = json.loads((out / SELECTION_FILE).read_text())
    assert {p: os.stat(p).st_mtime_ns for p in stamps} == stamps
    assert [e["trained_now"] for e in after["candidates"]] == [False, False]
    strip = [{k: v for k, v in e.items() if k != "trained_now"} for e in after["candidates"]]
    assert strip == [{k: v for k, v in e.items() if k != "trained_now"} for e in before["candidates"]]
    assert after["chosen"] == before["chosen"]
    # other training settings, or other data, in the same folder are refused, naming --out
    capsys.readouterr()
    assert _select(data, out, "--lr", "5e-4") == 2
    err = capsys.readouterr().err
    assert "--out: expected a fresh folder" in err and "lr differ" in err
    other = data.parent / "other"
    assert main(["generate", "--env", ENV, "--problems", "8", "--first-seed", "20", "--samples", "300", "--runs", "1",
                 "--states-per-problem", "6", "--out", str(other), "--no-progress"]) == 0
    capsys.readouterr()
    assert _select(other, out) == 2
    assert "data differ" in capsys.readouterr().err


def test_validation_seeds_a_dataset_holds_are_refused(selection, tmp_path, capsys):
    data, _ = selection  # seeds 0-7
    assert _select(data, tmp_path / "o", "--validation-seeds", "5") == 2
    err = capsys.readouterr().err
    assert "--validation-seeds: expected seeds no dataset holds" in err and "holds 0–7" in err
    assert not (tmp_path / "o" / "candidates").exists()  # refused before any training


def test_held_out_seeds_are_refused(tmp_path, capsys):
    with pytest.raises(InvalidInput) as err:
        SelectConfig(ENV, [str(tmp_path)], str(tmp_path / "o"), validation_seed=99_980, problems=50)
    assert err.value.field == "validation_seeds"
    assert main(["select", "--env", ENV, "--data", str(tmp_path), "--out", str(tmp_path / "o"),
                 "--validation-seeds", "100000", "--problems", "5"]) == 2
    assert "--validation-seeds: expected validation seeds below 100000" in capsys.readouterr().err
    SelectConfig(ENV, [str(tmp_path)], str(tmp_path / "o"), validation_seed=99_995, problems=5)  # 99999 is the last


def test_candidates_can_condition_on_the_boxes(selection, tmp_path, capsys):
    data, out = selection
    boxes = tmp_path / "boxes"
    assert main(["select", "--env", ENV, "--data", str(data), "--out", str(boxes), "--betas", "1e-3", "--latents", "3",
                 "--steps", "200", "--hidden", "16", "--log-every", "100", "--checkpoint-every", "100",
                 "--threads", "1", "--problems", "3", "--large-budget", "300", "--quiet", "--condition", "boxes"]) == 0
    chosen = json.loads((boxes / "chosen" / "config.json").read_text())["architecture"]
    assert chosen.get("set_shape") is not None and chosen.get("grid_shape") is None
    assert json.loads((out / "chosen" / "config.json").read_text())["architecture"].get("set_shape") is None
    capsys.readouterr()
    assert _select(data, out, "--condition", "boxes") == 2  # the vector candidates' folder, asked for boxes
    assert "condition differ" in capsys.readouterr().err
    with pytest.raises(InvalidInput) as err:
        SelectConfig(ENV, [str(data)], str(tmp_path / "o"), condition="discs")
    assert err.value.field == "condition"
    with pytest.raises(InvalidInput) as err:
        SelectConfig(ENV, [str(data)], str(tmp_path / "o"), condition="boxes", grid_cnn=True)
    assert err.value.field == "grid_cnn"

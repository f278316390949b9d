"""lsd demo on a freshly trained tiny model (the shipped ones are exercised by the README command)."""

import shutil

import pytest

from lsd.cli import main
from lsd.shipped import shipped_model_dir


@pytest.mark.slow
def test_demo_writes_tables_and_pictures(tmp_path):
    data, models = tmp_path / "data", tmp_path / "models"
    assert main(["generate", "--env", "lsd/Geometric2D-v0", "--problems", "30", "--out", str(data), "--samples", "500",
                 "--runs", "1", "--workers", "1", "--no-progress"]) == 0
    assert main(["train", "--env", "lsd/Geometric2D-v0", "--data", str(data), "--out", str(models / "geometric2d"),
                 "--steps", "2500", "--hidden", "64,64", "--threads", "1", "--no-progress"]) == 0
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--models", str(models), "--envs", "geometric2d", "--problems", "3",
                 "--samples", "100,200", "--workers", "1", "--quiet"]) == 0
    text = (out / "summary.md").read_text()
    assert "| learned:0.5 | 200 |" in text and "| uniform | 100 |" in text
    for f in ("learned_samples.png", "geometric2d/convergence.png", "geometric2d/results.csv"):
        assert (out / f).stat().st_size > 1000


@pytest.mark.slow
def test_demo_includes_the_lane_change(tmp_path):
    """The lane change's section and its row of learned_samples.png, on the shipped model at one small budget."""
    models = tmp_path / "models"
    shutil.copytree(shipped_model_dir("lane_change"), models / "lane_change")
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--models", str(models), "--envs", "lane_change", "--problems", "2",
                 "--samples", "100", "--workers", "1", "--quiet"]) == 0
    text = (out / "summary.md").read_text()
    assert "## lsd/LaneChange-v0" in text and "| learned:0.5 | 100 |" in text and "| uniform | 100 |" in text
    for f in ("learned_samples.png", "lane_change/convergence.png"):
        assert (out / f).stat().st_size > 1000
    assert len((out / "lane_change" / "results.csv").read_text().splitlines()) == 1 + 2 * 2  # problems x samplers


def test_demo_refuses_a_model_it_does_not_cover(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "d"), "--envs", "maze_low"]) == 2
    assert "--envs: expected models of the demo" in capsys.readouterr().err


def test_demo_without_models_says_how_to_make_them(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "d"), "--models", str(tmp_path / "none")]) == 2
    assert "scripts/make_models.sh" in capsys.readouterr().err

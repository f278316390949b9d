"""generate -> train -> evaluate through the CLI, on a toy problem where learned sampling must win."""

import csv

import pytest

from lsd.cli import main


@pytest.mark.slow
def test_pipeline_learned_beats_uniform_on_a_narrow_gap(tmp_path):
    data, model, out = tmp_path / "data", tmp_path / "model", tmp_path / "eval"
    assert main(["generate", "--env", "lsd/NarrowGap2D-v0", "--problems", "200", "--out", str(data), "--samples", "1500",
                 "--runs", "1", "--workers", "1", "--no-progress"]) == 0
    assert main(["train", "--env", "lsd/NarrowGap2D-v0", "--data", str(data), "--out", str(model), "--steps", "3000",
                 "--hidden", "128,128", "--threads", "1", "--no-progress"]) == 0
    assert (model / "model.safetensors").exists() and (model / "config.json").exists()
    # evaluation problems (seeds 10000+) were not used for training (seeds 0..199)
    assert main(["evaluate", "--env", "lsd/NarrowGap2D-v0", "--model", str(model), "--samplers", "uniform,learned:0.5",
                 "--samples", "50,100", "--problems", "30", "--first-seed", "10000", "--out", str(out), "--quiet"]) == 0
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 30 * 2 * 2
    rate = lambda s, n: sum(r["success"] == "True" for r in rows if r["sampler"] == s and r["n_samples"] == n) / 30  # noqa: E731
    for n in ("50", "100"):
        assert rate("learned:0.5", n) >= rate("uniform", n) + 0.25, (n, rate("learned:0.5", n), rate("uniform", n))


def test_train_rejects_a_dataset_of_another_env(tmp_path):
    data = tmp_path / "data"
    assert main(["generate", "--env", "lsd/NarrowGap2D-v0", "--problems", "4", "--out", str(data), "--samples", "300",
                 "--runs", "1", "--workers", "1", "--no-progress"]) == 0
    assert main(["train", "--env", "lsd/Geometric2D-v0", "--data", str(data), "--out", str(tmp_path / "m"),
                 "--steps", "10", "--no-progress"]) == 2

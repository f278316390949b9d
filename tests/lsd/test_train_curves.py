"""Overfitting made visible and stopped: training and held-out curves, the learning-curve PNG, early stopping."""

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from lsd.cli import main  # noqa: E402
from lsd.generate import generate_dataset  # noqa: E402
from planners.errors import InvalidInput  # noqa: E402
from wrappers.learning.model_io import load_model  # noqa: E402
from wrappers.learning.training import TrainConfig, train_cvae  # noqa: E402


def _memorizable(n=60, seed=0):
    """Rows a big model memorizes: states unrelated to their conditions."""
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 2)), rng.normal(size=(n, 3))


def _config(**kw):
    base = dict(steps=3000, batch_size=32, hidden=(256, 256), log_every=50, lr=3e-3, early_stopping=3,
                checkpoint_every=200, num_threads=1)
    return TrainConfig(**{**base, **kw})


def test_early_stopping_stops_before_the_last_step_and_keeps_the_best_weights():
    x, y = _memorizable()
    result = train_cvae(x, y, _config(), progress=False)
    stop = result.early_stopping
    assert stop["stopped_at"] is not None and stop["stopped_at"] < 3000 and result.steps_run == stop["stopped_at"]
    val = [h["val_loss"] for h in result.history]
    best = int(np.argmin(val))
    assert stop["best_step"] == result.history[best]["step"] < stop["stopped_at"]
    assert len(val) - 1 - best == 3                                   # stopped after 3 evaluations without a gain
    assert result.final["val_loss"] == pytest.approx(val[best], rel=1e-6)   # the model holds the best weights
    last = result.history[-1]
    assert last["val_recon"] > 2 * last["train_eval_recon"]          # memorized: held-out far above training


def test_without_early_stopping_every_step_runs():
    x, y = _memorizable()
    result = train_cvae(x, y, _config(early_stopping=None, steps=300), progress=False)
    assert result.steps_run == 300 and result.early_stopping is None
    assert {"train_eval_recon", "train_eval_kl", "val_recon", "val_kl"} <= set(result.history[-1])


def test_early_stopping_resumes_to_the_same_weights(tmp_path):
    x, y = _memorizable()
    whole = train_cvae(x, y, _config(), out_dir=tmp_path / "a", progress=False)
    train_cvae(x, y, _config(steps=200), out_dir=tmp_path / "b", progress=False)           # interrupted at 200
    resumed = train_cvae(x, y, _config(), out_dir=tmp_path / "b", progress=False)
    assert resumed.resumed_from == 200 and resumed.early_stopping == whole.early_stopping
    for key, value in whole.model.state_dict().items():
        assert torch.equal(value, resumed.model.state_dict()[key]), key
    again = train_cvae(x, y, _config(), out_dir=tmp_path / "b", progress=False)           # stopped: nothing to do
    assert again.steps_run == 0 and again.early_stopping == whole.early_stopping


def test_early_stopping_needs_held_out_rows():
    with pytest.raises(InvalidInput, match="early_stopping"):
        TrainConfig(early_stopping=2, val_fraction=0.0)
    with pytest.raises(InvalidInput, match="early_stopping"):
        TrainConfig(early_stopping=0)
    x, y = _memorizable()
    with pytest.raises(InvalidInput, match="early_stopping"):
        train_cvae(x, y, _config(), progress=False, n_val=0)


def test_lsd_train_writes_both_curves_the_png_and_holds_out_whole_problems(tmp_path, capsys):
    data = tmp_path / "data"
    generate_dataset(str(data), "lsd/Geometric2D-v0", 10, n_samples=300, runs=1, states_per_problem=5,
                     progress=False)
    out = tmp_path / "model"
    assert main(["train", "--env", "lsd/Geometric2D-v0", "--data", str(data), "--out", str(out), "--steps", "2000",
                 "--hidden", "256,256", "--lr", "3e-3", "--batch-size", "32", "--log-every", "50",
                 "--early-stopping", "3", "--val-fraction", "0.2", "--threads", "1", "--no-progress"]) == 0
    assert "early stopping: stopped at step" in capsys.readouterr().out
    record = json.loads((out / "training.json").read_text())
    png = (out / "learning_curve.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    assert record["val_split"] == "problem"
    for entry in record["history"]:
        assert {"train_eval_recon", "train_eval_kl", "val_recon", "val_kl"} <= set(entry)
    stop = record["early_stopping"]
    assert stop["stopped_at"] < 2000 and stop["best_step"] < stop["stopped_at"]
    assert record["final"]["val_loss"] == pytest.approx(min(h["val_loss"] for h in record["history"]), rel=1e-6)
    # the held-out rows are whole problems: the two highest seeds that were solved
    from lsd.dataset_format import load_dataset

    _, yd, meta = load_dataset(str(data))
    seeds = np.unique(meta["problem"])
    held = seeds[-2:]
    assert record["held_out_rows"] == int(np.isin(meta["problem"], held).sum())
    model, config = load_model(out)
    low, high = model.condition_range                                # the training problems' conditions only
    trained = yd[~np.isin(meta["problem"], held)]
    np.testing.assert_allclose(low, trained.min(axis=0), rtol=1e-6)
    np.testing.assert_allclose(high, trained.max(axis=0), rtol=1e-6)
    assert config["metadata"]["early_stopping"] == stop and config["metadata"]["val_split"] == "problem"

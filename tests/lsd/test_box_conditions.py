"""`lsd train --condition boxes`: the dataset's rows get the exact boxes as their condition, the model records it,
and planning builds it from each problem; a model of one condition kind is refused where it cannot be built."""

import json

import numpy as np
import pytest

from lsd.box_conditions import box_condition_rows
from lsd.cli import main
from lsd.cli.train import add_arguments
from lsd.dataset_format import load_dataset
from lsd_envs.registration import make_env
from planners.errors import DatasetError, InvalidInput, ModelFileError
from wrappers.obstacle_sets import CONDITIONS, box_set


@pytest.fixture(scope="module")
def geo_data(tmp_path_factory):
    out = tmp_path_factory.mktemp("geo") / "data"
    assert main(["generate", "--env", "lsd/Geometric2D-v0", "--problems", "8", "--out", str(out), "--samples", "400",
                 "--runs", "1", "--workers", "1", "--states-per-problem", "10", "--no-progress"]) == 0
    return out


def test_the_flag_offers_the_condition_kinds():
    import argparse

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["--data", "d", "--out", "o"])
    assert args.condition == "vector"
    assert parser.parse_args(["--data", "d", "--out", "o", "--condition", "boxes"]).condition == "boxes"
    choices = next(a.choices for a in parser._actions if a.dest == "condition")
    assert tuple(choices) == CONDITIONS
    with pytest.raises(SystemExit):
        parser.parse_args(["--data", "d", "--out", "o", "--condition", "spheres"])


def test_rows_get_the_exact_boxes_of_their_problem(geo_data):
    x, y, meta = load_dataset(geo_data)
    env = make_env("lsd/Geometric2D-v0")
    (ys,), record = box_condition_rows(env, [(geo_data, y, meta)])
    assert record["max_boxes"] == 10 and record["vector_dim"] == 125 and record["grid_size"] == 121
    assert ys.shape == (y.shape[0], 4 + 10 * 5)
    np.testing.assert_array_equal(ys[:, :4], y[:, :4])
    for seed in np.unique(meta["problem"])[:3].tolist():   # the independent way: the env at that seed
        env.reset(seed=seed)
        rows = ys[meta["problem"] == seed]
        np.testing.assert_array_equal(rows, np.tile(rows[0], (rows.shape[0], 1)))
        np.testing.assert_array_equal(rows[0, 4:], box_set(env.unwrapped.problem, 10).ravel())
    # a stored condition that is not the env's for the problem is refused
    bad = y.copy()
    bad[meta["problem"] == meta["problem"][0], 0] += 0.5
    with pytest.raises(DatasetError, match="stored condition"):
        box_condition_rows(env, [(geo_data, bad, meta)])


@pytest.mark.slow
def test_train_boxes_end_to_end_and_refusals(geo_data, tmp_path, capsys):
    model = tmp_path / "model"
    assert main(["train", "--env", "lsd/Geometric2D-v0", "--data", str(geo_data), "--out", str(model), "--steps", "60",
                 "--hidden", "16", "--condition", "boxes", "--threads", "1", "--no-progress"]) == 0
    cfg = json.loads((model / "config.json").read_text())
    assert cfg["architecture"]["set_shape"] == [10, 5] and cfg["architecture"]["y_dim"] == 54
    assert cfg["metadata"]["condition"]["kind"] == "boxes"
    assert json.loads((model / "training.json").read_text())["config"]["set_shape"] == [10, 5]

    from lsd.sampling import sampler_for_env
    from wrappers.samplers import check_model_dir

    env = make_env("lsd/Geometric2D-v0")
    env.reset(seed=50000)
    sampler = sampler_for_env("learned:1", env, seed=0, model=str(model))
    states = sampler.sample(40)
    assert states.shape == (40, 2) and env.unwrapped.problem.is_valid(states).all()
    check_model_dir(str(model), "lsd/Geometric2D-v0")
    # a problem with more boxes than the model's slots (same family, 20 cubes) is refused with the reason
    with pytest.raises(ModelFileError, match="at most 10 boxes"):
        check_model_dir(str(model), "lsd/Geometric2D-v1")
    # fewer boxes are padding: fine
    check_model_dir(str(model), "lsd/Geometric2D-v0", env_kwargs={"n_obstacles": 4})
    capsys.readouterr()
    # a vector model refuses the boxes condition's size and the other way round: y sizes differ
    plain = tmp_path / "plain"
    assert main(["train", "--env", "lsd/Geometric2D-v0", "--data", str(geo_data), "--out", str(plain), "--steps", "20",
                 "--hidden", "16", "--threads", "1", "--no-progress"]) == 0
    from wrappers.learned_sampler import LearnedSampler
    from wrappers.learning.model_io import load_model
    from wrappers.obstacle_sets import model_condition

    boxes_model, _ = load_model(model)
    vector_model, _ = load_model(plain)
    y_boxes = model_condition(boxes_model, env.unwrapped.conditioning_vector(), env.unwrapped.problem)
    with pytest.raises(InvalidInput, match="conditioning"):
        LearnedSampler(vector_model, y_boxes, env.unwrapped.problem)
    with pytest.raises(InvalidInput, match="conditioning"):
        LearnedSampler(boxes_model, y_boxes, env.unwrapped.problem)
    # resuming the boxes run's folder as a vector run is refused (the checkpoint's condition)
    assert main(["train", "--env", "lsd/Geometric2D-v0", "--data", str(geo_data), "--out", str(model), "--steps", "80",
                 "--hidden", "16", "--threads", "1", "--no-progress"]) == 2
    assert "set_shape" in capsys.readouterr().err


def test_train_boxes_refused_where_the_condition_has_no_grid_or_no_boxes(tmp_path, capsys):
    data = tmp_path / "gap"
    assert main(["generate", "--env", "lsd/NarrowGap2D-v0", "--problems", "3", "--out", str(data), "--samples", "300",
                 "--runs", "1", "--workers", "1", "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["train", "--env", "lsd/NarrowGap2D-v0", "--data", str(data), "--out", str(tmp_path / "m"),
                 "--steps", "5", "--condition", "boxes", "--no-progress"]) == 2
    assert "occupancy grid" in capsys.readouterr().err
    assert main(["train", "--env", "lsd/NarrowGap2D-v0", "--data", str(data), "--out", str(tmp_path / "m"),
                 "--steps", "5", "--condition", "boxes", "--grid-cnn", "--no-progress"]) == 2
    assert "--grid-cnn" in capsys.readouterr().err

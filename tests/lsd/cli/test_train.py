import numpy as np
import pytest

from lsd.cli import main
from lsd.train import dependent_rows, union_of_datasets


def test_dependent_rows_stay_within_one_problem():
    x = np.arange(14, dtype=float).reshape(7, 2)
    y = np.array([[0.0], [0.0], [0.0], [1.0], [1.0], [1.0], [1.0]])
    problem = np.array([5, 5, 5, 9, 9, 9, 9])
    xs, ys = dependent_rows(x, y, problem, 3)
    assert xs.shape == (1 + 2, 6) and ys[:, 0].tolist() == [0.0, 1.0, 1.0]
    assert xs[1].tolist() == x[3:6].ravel().tolist()


@pytest.mark.slow
def test_train_dependent_sets_and_sample_them(tmp_path):
    data, model = tmp_path / "data", tmp_path / "model"
    assert main(["generate", "--env", "lsd/NarrowGap2D-v0", "--problems", "12", "--out", str(data), "--samples", "600",
                 "--runs", "1", "--workers", "1", "--no-progress"]) == 0
    assert main(["train", "--env", "lsd/NarrowGap2D-v0", "--data", str(data), "--out", str(model), "--steps", "200",
                 "--hidden", "32", "--dependent", "3", "--threads", "1", "--no-progress"]) == 0
    import gymnasium as gym

    import lsd_envs  # noqa: F401
    from wrappers.learned_sampling import LearnedSampling

    env = LearnedSampling(gym.make("lsd/NarrowGap2D-v0"), str(model), lam=1.0)
    env.reset(seed=3)
    sampler = env.get_wrapper_attr("sampler")(seed=0)
    assert sampler.primary.dependent == 3 and sampler.sample(30).shape == (30, 2)


def test_train_bad_arguments(tmp_path):
    assert main(["train", "--env", "lsd/NarrowGap2D-v0", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "m")]) == 2


def test_union_holds_out_whole_problems_of_every_dataset():
    rng = np.random.default_rng(0)
    a_seeds, b_seeds = np.repeat([0, 1, 2, 3, 4], 3), np.repeat([3, 4, 5, 6, 7, 8, 9], 2)   # 3 and 4 in both
    a = (rng.random((15, 2)), rng.random((15, 4)), {"problem": a_seeds})
    b = (rng.random((14, 2)), rng.random((14, 4)), {"problem": b_seeds})
    x, y, group, n_val = union_of_datasets([a, b], 0.2)                 # 10 seeds: 8 and 9 held out
    assert n_val == 4 and x.shape == (29, 2) and y.shape == (29, 4)
    seed_of = group % 10
    held, train = set(seed_of[-n_val:].tolist()), set(seed_of[:-n_val].tolist())
    assert held == {8, 9} and not held & train
    # every row is there once, and a problem's rows in one dataset stay together, apart from the other's
    np.testing.assert_array_equal(np.sort(x[:, 0]), np.sort(np.concatenate([a[0][:, 0], b[0][:, 0]])))
    assert len(set(group[seed_of == 3].tolist())) == 2
    xs, _ = dependent_rows(x[:-n_val], y[:-n_val], group[:-n_val], 3)   # no set mixes the two datasets' seed 3
    assert xs.shape[0] == 5 * 1 + 0                                      # a: 5 problems of 3; b: none of 2 states
    x0, _, _, n0 = union_of_datasets([a, b], 0.0)
    assert n0 == 0 and x0.shape[0] == 29


@pytest.mark.slow
def test_train_on_two_datasets_records_both_and_holds_out_by_seed(tmp_path):
    import json

    from lsd.generate import generate_dataset

    env = "lsd/Geometric2D-v0"
    tiny = dict(n_samples=300, runs=1, states_per_problem=5, progress=False)
    first = generate_dataset(tmp_path / "a", env, 6, **tiny)
    second = generate_dataset(tmp_path / "b", env, 6, first_seed=3, **tiny)         # seeds 3-8, 3 shared
    assert main(["train", "--env", env, "--data", str(tmp_path / "a"), str(tmp_path / "b"), "--out",
                 str(tmp_path / "m"), "--steps", "30", "--hidden", "16", "--threads", "1", "--no-progress"]) == 0
    meta = json.loads((tmp_path / "m" / "config.json").read_text())["metadata"]
    assert meta["data_manifest_hashes"] == [first["dataset_sha256"], second["dataset_sha256"]]
    assert meta["data_dir"] == [str(tmp_path / "a"), str(tmp_path / "b")]
    assert meta["held_out_rows"] == 5 and meta["rows"] == 60           # seed 8 (of 0-8) held out, 5 states
    assert len(meta["data_manifest_hash"]) == 64
    assert main(["train", "--env", env, "--data", str(tmp_path / "a"), str(tmp_path / "b"), "--out",
                 str(tmp_path / "m0"), "--steps", "5", "--hidden", "8", "--dependent", "2", "--val-fraction", "0",
                 "--threads", "1", "--no-progress"]) == 0                  # dependent sets, nothing held out
    other = generate_dataset(tmp_path / "c", "lsd/Geometric3D-v0", 2, **tiny)
    assert other["complete"]
    assert main(["train", "--env", env, "--data", str(tmp_path / "a"), str(tmp_path / "c"), "--out",
                 str(tmp_path / "m2"), "--steps", "5"]) == 2                  # another env's data: refused


@pytest.mark.slow
def test_train_on_datasets_of_one_env_family(tmp_path):
    """The maze complexities' datasets make one model of lsd/MazeMixed-v1 (one family); the config says whose."""
    import json

    from lsd.generate import generate_dataset

    tiny = dict(n_samples=300, runs=1, states_per_problem=5, progress=False)
    low = generate_dataset(tmp_path / "low", "lsd/MazeLow-v1", 2, **tiny)
    high = generate_dataset(tmp_path / "high", "lsd/MazeHigh-v1", 2, **tiny)
    assert low["complete"] and high["complete"]
    data = ["--data", str(tmp_path / "low"), str(tmp_path / "high")]
    assert main(["train", "--env", "lsd/MazeMixed-v1", *data, "--out", str(tmp_path / "m"), "--steps", "5",
                 "--hidden", "8", "--threads", "1", "--no-progress"]) == 0
    meta = json.loads((tmp_path / "m" / "config.json").read_text())["metadata"]
    assert meta["env_id"] == "lsd/MazeMixed-v1"
    assert meta["data_env_ids"] == ["lsd/MazeLow-v1", "lsd/MazeHigh-v1"]
    assert meta["data_manifest_hashes"] == [low["dataset_sha256"], high["dataset_sha256"]]
    # a member of another family (v0 mazes are the family 'maze', not 'maze-v1'), or an env of none: refused
    assert main(["train", "--env", "lsd/MazeMixed-v0", *data, "--out", str(tmp_path / "m0"), "--steps", "5"]) == 2
    assert main(["train", "--env", "lsd/NarrowPassage-v0", *data, "--out", str(tmp_path / "m1"), "--steps", "5"]) == 2


def test_train_model_needs_a_dataset(tmp_path):
    from lsd.train import train_model
    from planners.errors import InvalidInput

    with pytest.raises(InvalidInput, match="data"):
        train_model("lsd/Geometric2D-v0", [], tmp_path / "m", steps=5)


@pytest.mark.slow
def test_train_reads_the_env_from_the_manifest_and_saves_the_model_once(tmp_path, capsys):
    """``--env`` defaults to the dataset's env; the model folder's config holds the training record (one save)."""
    import json

    data, model = tmp_path / "data", tmp_path / "model"
    assert main(["generate", "--env", "lsd/NarrowGap2D-v0", "--problems", "12", "--out", str(data), "--samples",
                 "400", "--runs", "1", "--workers", "1", "--no-progress"]) == 0
    assert main(["train", "--data", str(data), "--out", str(model), "--steps", "60", "--hidden", "16",
                 "--threads", "1", "--no-progress"]) == 0
    config = json.loads((model / "config.json").read_text())
    assert config["env_id"] == "lsd/NarrowGap2D-v0"
    meta = config["metadata"]
    assert meta["training"]["steps_run"] == 60 and meta["train_steps"] == 60 and "train_config" in meta
    assert not (model / "checkpoints" / "model").exists()  # no second copy of the final model
    assert main(["train", "--data", str(tmp_path), "--out", str(tmp_path / "m2"), "--steps", "10"]) == 2
    assert "manifest.json" in capsys.readouterr().err

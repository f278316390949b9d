import numpy as np
import pytest

from lsd.cli import main
from lsd.train import dependent_rows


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

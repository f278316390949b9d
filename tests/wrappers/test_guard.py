"""The out-of-distribution guard (wrappers.ood_guard): λ shrinks on mismatched problems, not on matched ones."""

import json
import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from lsd.evaluate import EvalConfig, run_evaluation  # noqa: E402
from lsd.results import read_results  # noqa: E402
from lsd.shipped import shipped_model_dir  # noqa: E402
from lsd_envs.registration import make_env  # noqa: E402
from planners.core import box_world_problem  # noqa: E402
from planners.errors import InvalidInput, ModelFileError  # noqa: E402
from planners.samplers import MixtureSampler  # noqa: E402
from planners.samplers.conformance import sampler_checks  # noqa: E402
from wrappers.learned_sampler import LearnedSampler  # noqa: E402
from wrappers.learned_sampling import LearnedSampling  # noqa: E402
from wrappers.learning.cvae import CVAE  # noqa: E402
from wrappers.learning.model_io import load_model, save_model  # noqa: E402
from wrappers.ood_guard import GuardedMixture  # noqa: E402
from wrappers.samplers import SamplerSpec, make_sampler  # noqa: E402

BOX = ([0.3, 0.3], [0.7, 0.7])


def _model(states, y_dim=1, seed=0):
    """A small untrained CVAE whose normalization puts its draws around ``states``."""
    torch.manual_seed(seed)
    model = CVAE(x_dim=2, y_dim=y_dim, latent_dim=2, hidden=(8,))
    model.fit_normalization(np.asarray(states), np.zeros((len(states), y_dim)))
    return model


def _problem(boxes):
    return box_world_problem(([0, 0], [1, 1]), boxes, [0.05, 0.05], [0.95, 0.95], 0.05)


def _inside_box(n=200):
    return 0.4 + 0.2 * np.random.default_rng(0).random((n, 2))    # [0.4, 0.6]^2, inside BOX


def test_mostly_invalid_learned_samples_shrink_lambda():
    problem = _problem([BOX])                                      # the box covers where the model draws
    mix = GuardedMixture.with_uniform(LearnedSampler(_model(_inside_box()), [0.0], problem, rng=0), problem,
                                      lam=0.9, seed=0)
    x = mix.sample(400)
    report = mix.report
    assert report["ood"] == "rejection" and report["first_rejection_rate"] > 0.5
    assert report["lambda_used"] == pytest.approx(0.9 * min(0.25, 1 - report["first_rejection_rate"]))
    k = int(math.floor(report["lambda_used"] * 400 + 1e-12))
    assert mix.last_counts == (k, 400 - k) and k < 0.25 * 400
    assert problem.is_valid(x).all()
    assert report["condition_excess"] is None                      # no recorded range: the rejection test only


def test_matched_problem_keeps_lambda():
    problem = _problem([BOX])
    model = _model(np.random.default_rng(1).random((200, 2)) * np.array([0.25, 1.0]))   # draws left of the box
    model.condition_range = (np.array([-1.0]), np.array([1.0]))
    mix = GuardedMixture.with_uniform(LearnedSampler(model, [0.5], problem, rng=0), problem, lam=0.9, seed=0)
    assert mix.expected_coverage(100) == int((1 - 0.9) * 100)      # decided before the first states
    mix.sample(100)
    assert mix.report["ood"] == "" and mix.report["lambda_used"] == 0.9 and mix.last_counts == (90, 10)
    assert mix.report["first_rejection_rate"] < 0.5 and mix.report["condition_excess"] == 0.0


def test_conditioning_outside_the_training_range_shrinks_lambda():
    problem = _problem([])
    model = _model(np.random.default_rng(1).random((200, 2)), y_dim=3)
    model.condition_range = (np.zeros(3), np.ones(3))
    for y, tripped in (([0.5, 1.05, 0.0], False), ([0.5, 1.2, 0.0], True), ([0.5, 0.5, -3.0], True)):
        mix = GuardedMixture.with_uniform(LearnedSampler(model, y, problem, rng=0), problem, lam=0.5, seed=0)
        mix.sample(50)
        assert (mix.report["ood"] == "condition") == tripped, y
        assert mix.report["lambda_used"] == (0.125 if tripped else 0.5)
        assert mix.report["features_out_of_range"] == ([1] if y[1] > 1.1 else [2] if tripped else [])


def test_reset_decides_again_and_a_seed_repeats():
    problem = _problem([BOX])
    mix = GuardedMixture.with_uniform(LearnedSampler(_model(_inside_box()), [0.0], problem, rng=0), problem,
                                      lam=0.9, seed=0)
    mix.reset(3)
    a = mix.sample(64)
    assert mix.report is not None
    mix.reset(3)
    assert mix.report is None and mix.lam == 0.9
    assert np.array_equal(mix.sample(64), a)


@pytest.mark.parametrize("where", ["inside", "outside"])
def test_guarded_mixture_passes_the_sampler_checks(where):
    problem = _problem([BOX])
    states = _inside_box() if where == "inside" else np.random.default_rng(1).random((200, 2)) * 0.25
    model = _model(states)

    def make(p):
        return GuardedMixture.with_uniform(LearnedSampler(model, [0.0], p, rng=0), p, lam=0.7, seed=0)

    for name, check in sampler_checks(make, problem):
        check()                                                    # AssertionError names the check
        assert name


def test_probe_states_come_first_and_count_in_the_rejection_rate():
    problem = _problem([BOX])
    learned = LearnedSampler(_model(np.random.default_rng(2).random((200, 2))), [0.0], problem, rng=0)
    rate = learned.probe(100)
    kept = learned._pending.copy()
    assert learned.drawn == 100 and learned.accepted == kept.shape[0]
    assert learned.rejection_rate == pytest.approx(rate)
    x = learned.sample(kept.shape[0] + 5)
    assert np.array_equal(x[: kept.shape[0]], kept) and problem.is_valid(x).all()


def test_settings_are_checked():
    problem = _problem([])
    learned = LearnedSampler(_model(np.random.default_rng(1).random((50, 2))), [0.0], problem, rng=0)
    for bad in ({"max_rejection": 1.0}, {"shrink": 1.5}, {"probe": 0}, {"range_margin": -1}):
        with pytest.raises(InvalidInput, match=next(iter(bad))):
            GuardedMixture.with_uniform(learned, problem, **bad)
    with pytest.raises(InvalidInput, match="guard"):
        GuardedMixture.with_uniform(learned, problem, treshold=0.5)
    with pytest.raises(InvalidInput, match="primary"):
        GuardedMixture(MixtureSampler(learned, learned), learned)
    with pytest.raises(InvalidInput, match="guard one of"):
        SamplerSpec.parse("learned:0.5:1:0.5")


def test_spec_guard_default_follows_the_model():
    problem = _problem([])
    model = _model(np.random.default_rng(1).random((50, 2)))
    kwargs = {"model": model, "conditioning": [0.0], "seed": 4}
    old = make_sampler("learned:0.5", problem, **kwargs)           # no recorded range: unguarded, as before
    assert type(old) is MixtureSampler
    plain = MixtureSampler.with_uniform(LearnedSampler(model, [0.0], problem, rng=4), problem, lam=0.5, seed=4)
    assert np.array_equal(old.sample(40), plain.sample(40))
    assert isinstance(make_sampler("learned:0.5:1:1", problem, **kwargs), GuardedMixture)
    model.condition_range = (np.array([0.0]), np.array([1.0]))    # a model that records its range
    assert isinstance(make_sampler("learned:0.5", problem, **kwargs), GuardedMixture)
    assert type(make_sampler("learned:0.5:1:0", problem, **kwargs)) is MixtureSampler


def test_load_model_reads_the_condition_range(tmp_path):
    model = _model(np.random.default_rng(1).random((50, 2)), y_dim=2)
    save_model(model, tmp_path / "old", {})
    assert load_model(tmp_path / "old")[0].condition_range is None
    save_model(model, tmp_path / "new", {"condition_range": {"min": [0, 1], "max": [2, 3]}})
    low, high = load_model(tmp_path / "new")[0].condition_range
    assert low.tolist() == [0, 1] and high.tolist() == [2, 3]
    for bad in ({"min": [0], "max": [1]}, {"min": [2, 2], "max": [1, 3]}, [1, 2], {"min": [0, None], "max": [1, 1]}):
        save_model(model, tmp_path / "bad", {"condition_range": bad})
        with pytest.raises(ModelFileError, match="condition_range"):
            load_model(tmp_path / "bad")


def test_shipped_geometric2d_model_is_not_guarded_on_a_matched_problem():
    env = LearnedSampling(make_env("lsd/Geometric2D-v0"), str(shipped_model_dir("geometric2d")), lam=0.5,
                          guard=True)
    env.reset(seed=100_000)
    sampler = env.sampler(seed=0)
    sampler.sample(300)
    assert isinstance(sampler, GuardedMixture)
    assert sampler.report["ood"] == "" and sampler.report["lambda_used"] == 0.5
    with pytest.raises(InvalidInput, match="guard"):
        LearnedSampling(make_env("lsd/Geometric2D-v0"), str(shipped_model_dir("geometric2d")), guard="yes")


def test_shipped_geometric2d_model_on_cubes_over_its_samples_falls_back():
    env = make_env("lsd/Geometric2D-v0")
    env.reset(seed=100_001)
    base = env.unwrapped
    model = load_model(shipped_model_dir("geometric2d"))[0]
    problem = base.problem
    start, goal = np.asarray(problem.start), np.asarray(problem.goal.center)
    low, high = np.asarray(problem.space.low), np.asarray(problem.space.high)
    cells = 20                                                     # cubes everywhere but the start's and goal's cells
    width = (high - low) / cells
    corners = low + width * np.stack(np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij"), -1).reshape(-1, 2)
    free = np.zeros(len(corners), bool)
    for p in (start, goal):
        free |= ((p >= corners) & (p <= corners + width)).all(axis=1)
    boxes = [(c, c + width) for c in corners[~free]]
    blocked = box_world_problem((low, high), boxes, start, goal, 0.01)
    y = base.conditioning_vector()
    mix = make_sampler("learned:0.9:1:1", blocked, model=model, conditioning=y, seed=0)
    assert blocked.is_valid(mix.sample(100)).all()
    assert mix.report["ood"] == "rejection" and mix.report["first_rejection_rate"] > 0.8
    assert mix.report["lambda_used"] < 0.9 * 0.25
    matched = make_sampler("learned:0.9:1:1", problem, model=model, conditioning=y, seed=0)
    matched.sample(100)
    assert matched.report["ood"] == "" and matched.report["lambda_used"] == 0.9


def test_evaluate_rows_record_lambda_used_and_ood(tmp_path):
    env = make_env("lsd/Geometric2D-v0")
    env.reset(seed=0)
    y_dim = env.unwrapped.conditioning_vector().size
    model = CVAE(x_dim=2, y_dim=y_dim, latent_dim=2, hidden=(8,))
    model.fit_normalization(np.random.default_rng(0).random((30, 2)), np.zeros((30, y_dim)))
    ranges = {"min": [0.0] * y_dim, "max": [0.0] * y_dim}          # every real condition lies outside
    save_model(model, tmp_path / "model", {"env_id": "lsd/Geometric2D-v0", "condition_range": ranges})
    rows = run_evaluation(EvalConfig(env_id="lsd/Geometric2D-v0", samplers=["uniform", "learned:0.8", "learned:0.8:1:0"],
                                     budgets=[60], problems=2, model=str(tmp_path / "model"), out=str(tmp_path / "ev"),
                                     plots=False), progress=False)
    by = {r["sampler"]: r for r in rows if r["problem"] == 0}
    assert "condition" in by["learned:0.8"]["ood"]
    assert by["learned:0.8"]["lambda_used"] <= 0.2 + 1e-12
    assert by["learned:0.8:1:0"]["ood"] == "" and by["learned:0.8:1:0"]["lambda_used"] == 0.8
    assert math.isnan(by["uniform"]["lambda_used"]) and by["uniform"]["ood"] == ""
    again = read_results(tmp_path / "ev" / "results.csv")
    assert [r["lambda_used"] for r in again][:3] == pytest.approx([r["lambda_used"] for r in rows][:3], nan_ok=True)
    assert json.loads((tmp_path / "ev" / "eval_config.json").read_text())["samplers"][1] == "learned:0.8"


def test_results_written_before_the_guard_columns_still_read():
    rows = read_results("benchmarks/results/learned/geometric2d/results.csv")
    assert rows and "lambda_used" not in rows[0] and "ood" not in rows[0]

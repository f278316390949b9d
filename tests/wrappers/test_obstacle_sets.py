"""The obstacles' set as a CVAE condition: the DeepSets encoder, the set-conditioned CVAE, its files, and the
condition built from a problem at planning time (wrappers.obstacle_sets)."""

import json

import numpy as np
import pytest
import torch

from planners.core import box_world_problem
from planners.errors import InvalidInput, ModelFileError
from wrappers.learned_sampler import LearnedSampler
from wrappers.learning.cvae import CVAE
from wrappers.learning.layers import SetEncoder
from wrappers.learning.model_io import CONFIG_FILE, load_model, save_model
from wrappers.learning.training import TrainConfig, train_cvae
from wrappers.obstacle_sets import box_condition, box_set, condition_record, model_condition, read_condition

K, D = 6, 2
F = 2 * D + 1


def random_sets(rng, n, present):
    """(n, K * F) padded sets: ``present`` boxes of [lo, hi, 1], the other slots [garbage..., 0]."""
    lo = rng.random((n, K, D)) * 0.7
    sets = np.concatenate([lo, lo + 0.1 + 0.2 * rng.random((n, K, D)), np.zeros((n, K, 1))], axis=2)
    sets[:, :present, -1] = 1.0
    sets[:, present:, :-1] = rng.normal(size=(n, K - present, F - 1)) * 50  # what padding holds must not matter
    return sets


def set_model(seed=0, n=300):
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    y = np.concatenate([rng.random((n, 4)), random_sets(rng, n, 4).reshape(n, -1)], axis=1)
    x = y[:, :2] + 0.05 * rng.normal(size=(n, 2))
    model = CVAE(x_dim=2, y_dim=y.shape[1], latent_dim=2, hidden=(16, 16), set_shape=(K, F), set_hidden=(8,),
                 set_features=6)
    model.fit_normalization(x, y)
    return model, y


def permuted(y, order):
    """``y`` with its set's slots reordered by ``order``."""
    head, sets = y[..., :4], y[..., 4:].reshape(*y.shape[:-1], K, F)
    return np.concatenate([head, sets[..., order, :].reshape(*y.shape[:-1], K * F)], axis=-1)


def test_set_encoder_is_permutation_invariant_and_blind_to_padding():
    rng = np.random.default_rng(1)
    torch.manual_seed(1)
    enc = SetEncoder((K, F), hidden=(16, 16), features=8)
    sets = torch.tensor(random_sets(rng, 10, 4).reshape(10, -1), dtype=torch.float32)
    base = enc(sets)
    for _ in range(5):
        order = rng.permutation(K)
        again = enc(sets.reshape(10, K, F)[:, order].reshape(10, -1))
        torch.testing.assert_close(again, base, rtol=1e-5, atol=1e-6)
    # the padded slots' values change nothing; nor does more padding (the encoder takes any number of slots)
    other = sets.clone().reshape(10, K, F)
    other[:, 4:, :-1] = torch.randn(10, K - 4, F - 1) * 1e3
    torch.testing.assert_close(enc(other.reshape(10, -1)), base, rtol=0, atol=0)
    longer = torch.cat([sets, torch.zeros(10, 3 * F)], dim=1)
    torch.testing.assert_close(enc(longer), base, rtol=1e-6, atol=1e-7)
    # but the boxes themselves count: moving one changes the features, and so does dropping one
    moved = sets.clone().reshape(10, K, F)
    moved[:, 0, 0] += 0.3
    assert not torch.allclose(enc(moved.reshape(10, -1)), base)
    fewer = sets.clone().reshape(10, K, F)
    fewer[:, 3, -1] = 0.0
    assert not torch.allclose(enc(fewer.reshape(10, -1)), base)


def test_set_encoder_refuses_bad_shapes():
    with pytest.raises(InvalidInput, match="set_shape"):
        SetEncoder((5,))
    with pytest.raises(InvalidInput, match="set_shape"):
        SetEncoder((5, 1))


def test_cvae_decoder_output_is_permutation_invariant():
    model, y = set_model()
    rng = np.random.default_rng(2)
    z = rng.standard_normal((64, 2))
    base = model.decode(z, y[0])
    for _ in range(4):
        order = rng.permutation(K)
        np.testing.assert_allclose(model.decode(z, permuted(y[0], order)), base, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(model.conditioned(permuted(y[0], order)).sample_numpy(32, rng=0),
                                   model.conditioned(y[0]).sample_numpy(32, rng=0), rtol=1e-5, atol=1e-6)
    # the normalisation is shared by the slots (per feature, over present boxes); masks are left as they are
    mean = model.y_mean[4:].reshape(K, F).numpy()
    std = model.y_std[4:].reshape(K, F).numpy()
    assert np.all(mean == mean[0]) and np.all(std == std[0]) and mean[0, -1] == 0 and std[0, -1] == 1
    present = y[:, 4:].reshape(-1, K, F)[:, :4, :-1].reshape(-1, F - 1)   # the first 4 slots hold the boxes
    np.testing.assert_allclose(mean[0, :-1], present.mean(axis=0), rtol=1e-5)
    # a different set gives different draws (the condition is read)
    other = y[0].copy()
    other[4:4 + D] += 0.2
    assert not np.allclose(model.decode(z, other), base)


def test_set_and_grid_encoders_exclude_each_other():
    with pytest.raises(InvalidInput, match="set_shape"):
        CVAE(x_dim=2, y_dim=4 + 9 + K * F, grid_shape=(3, 3), set_shape=(K, F))
    with pytest.raises(InvalidInput, match="set_shape"):
        CVAE(x_dim=2, y_dim=5, set_shape=(K, F))
    with pytest.raises(InvalidInput, match="set_shape"):
        TrainConfig(steps=1, grid_shape=(3, 3), set_shape=(K, F))
    plain = TrainConfig(steps=1)
    assert "set_shape" not in plain.record() and TrainConfig.from_dict(plain.record()) == plain
    withset = TrainConfig(steps=1, set_shape=(K, F))
    assert withset.record()["set_shape"] == [K, F] and TrainConfig.from_dict(withset.record()) == withset


def test_trained_set_model_round_trips_through_safetensors(tmp_path):
    rng = np.random.default_rng(3)
    n = 400
    y = np.concatenate([rng.random((n, 4)), random_sets(rng, n, 5).reshape(n, -1)], axis=1)
    x = y[:, 4:6] + 0.05 * rng.normal(size=(n, 2))    # states near the first box's lower corner
    config = TrainConfig(steps=30, hidden=(16,), set_shape=(K, F), set_hidden=(8,), set_features=4,
                         checkpoint_every=None, log_every=10, num_threads=1)
    record = {"kind": "boxes", "max_boxes": K, "box_dim": D, "vector_dim": 4 + 9, "grid_size": 9}
    result = train_cvae(x, y, config, out_dir=tmp_path / "run", progress=False, metadata={"condition": record})
    assert result.model.condition == record and result.model.set_encoder is not None
    again, cfg = load_model(tmp_path / "run" / "model")
    assert cfg["architecture"]["set_shape"] == [K, F] and again.condition == record
    np.testing.assert_array_equal(again.sample_numpy(y[0], 16, rng=5), result.model.sample_numpy(y[0], 16, rng=5))
    assert "pickle" not in (tmp_path / "run" / "model" / CONFIG_FILE).read_text()
    # a resumed run must keep the condition: the same folder without the set is refused
    with pytest.raises(InvalidInput, match="set_shape"):
        train_cvae(x, y, TrainConfig(steps=40, hidden=(16,), checkpoint_every=None, log_every=10, num_threads=1),
                   out_dir=tmp_path / "run", progress=False)


def test_load_refuses_a_condition_record_that_does_not_fit(tmp_path):
    model, _ = set_model()
    good = {"kind": "boxes", "max_boxes": K, "box_dim": D, "vector_dim": 4 + 9, "grid_size": 9}
    save_model(model, tmp_path / "m", {"condition": good})
    assert load_model(tmp_path / "m")[0].condition == good
    for bad, match in (({**good, "max_boxes": K + 1}, "condition"), ({**good, "kind": "spheres"}, "kind"),
                       ({**good, "box_dim": 1, "max_boxes": 10}, "set_shape")):
        save_model(model, tmp_path / "b", {"condition": bad})
        with pytest.raises(ModelFileError, match=match):
            load_model(tmp_path / "b")
    cfg = json.loads((tmp_path / "m" / CONFIG_FILE).read_text())
    assert cfg["metadata"]["condition"]["kind"] == "boxes"
    assert read_condition(None, 10) is None and read_condition({"kind": "vector"}, 10) is None


# ------------------------------------------------------------------ the condition of a problem
def two_box_problem(boxes=(([0.2, 0.2], [0.4, 0.5]), ([0.6, 0.1], [0.8, 0.3]))):
    problem = box_world_problem(([0, 0], [1, 1]), list(boxes), [0.05, 0.05], [0.95, 0.95], 0.05)
    problem.conditioning["occupancy"] = problem.boxes.occupancy_grid(problem.space.low, problem.space.high, 3)
    return problem


def vector_of(problem):
    c = problem.conditioning
    return np.concatenate([c["start"], c["goal"], c["occupancy"].ravel()]).astype(np.float32)


def test_box_condition_replaces_the_grid_with_the_exact_boxes():
    problem = two_box_problem()
    y = box_condition(vector_of(problem), problem, 4)
    assert y.shape == (4 + 4 * 5,)
    np.testing.assert_array_equal(y[:4], vector_of(problem)[:4])
    slots = y[4:].reshape(4, 5)
    np.testing.assert_allclose(slots[:2, :2], problem.boxes.lo)
    np.testing.assert_allclose(slots[:2, 2:4], problem.boxes.hi)
    assert slots[:, -1].tolist() == [1, 1, 0, 0] and not slots[2:].any()
    record = condition_record(vector_of(problem), problem, 4)
    assert record == {**record, "kind": "boxes", "max_boxes": 4, "box_dim": 2, "vector_dim": 13, "grid_size": 9}
    with pytest.raises(InvalidInput, match="at most 1 boxes"):
        box_set(problem, 1)
    with pytest.raises(InvalidInput, match="occupancy grid"):
        box_condition(vector_of(problem)[:-1], problem, 4)
    bare = box_world_problem(([0, 0], [1, 1]), [], [0.05, 0.05], [0.95, 0.95], 0.05)
    bare.boxes = None
    with pytest.raises(InvalidInput, match="problem.boxes"):
        box_set(bare, 4)


def test_learned_sampler_builds_the_set_condition_from_the_problem():
    problem = two_box_problem()
    rng = np.random.default_rng(4)
    n = 200
    head = np.tile(vector_of(problem)[:4], (n, 1))
    y = np.concatenate([head, np.tile(box_set(problem, 4).ravel(), (n, 1))], axis=1)
    model = CVAE(x_dim=2, y_dim=y.shape[1], latent_dim=2, hidden=(8,), set_shape=(4, 5), set_hidden=(8,),
                 set_features=4)
    model.fit_normalization(rng.random((n, 2)), y)
    model.condition = condition_record(vector_of(problem), problem, 4)
    sampler = LearnedSampler(model, vector_of(problem), problem, rng=0)
    np.testing.assert_array_equal(sampler.y, y[0])
    states = sampler.sample(50)
    assert states.shape == (50, 2) and problem.is_valid(states).all()
    # the same boxes listed in another order: the same condition up to the order of the slots, the same draws
    swapped = two_box_problem(boxes=(([0.6, 0.1], [0.8, 0.3]), ([0.2, 0.2], [0.4, 0.5])))
    again = LearnedSampler(model, vector_of(swapped), swapped, rng=0)
    np.testing.assert_allclose(again._decoder.sample_numpy(40, rng=1), sampler._decoder.sample_numpy(40, rng=1),
                               rtol=1e-5, atol=1e-6)
    # an already-built set condition, or a vector of another env, is refused by name
    with pytest.raises(InvalidInput, match="conditioning"):
        LearnedSampler(model, y[0], problem)
    with pytest.raises(InvalidInput, match="problem.boxes"):
        model_condition(model, vector_of(problem), two_box_problem(boxes=[([0.1, 0.1], [0.2, 0.2])] * 5))
    # a model without a set condition takes the vector as it is
    plain = CVAE(x_dim=2, y_dim=13, latent_dim=2, hidden=(8,))
    np.testing.assert_array_equal(model_condition(plain, vector_of(problem), problem), vector_of(problem))

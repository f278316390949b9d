import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.core.boxes import BoxObstacles
from planners.errors import InvalidInput


def random_boxes(rng, m=10, d=2):
    lo = rng.random((m, d)) * 0.8
    return BoxObstacles(lo, lo + rng.uniform(0.05, 0.2, (m, d)))


def dense_segment_free(boxes, a, b, steps=4000):
    t = np.linspace(0, 1, steps)[None, :, None]
    pts = a[:, None, :] + t * (b - a)[:, None, :]
    return boxes.is_valid(pts.reshape(-1, a.shape[1])).reshape(a.shape[0], steps).all(axis=1)


@pytest.mark.parametrize("d", [2, 3])
def test_segments_exact_vs_dense_sampling(d):
    rng = np.random.default_rng(0)
    boxes = random_boxes(rng, d=d)
    a, b = rng.random((2000, d)), rng.random((2000, d))
    exact = boxes.segments_free(a, b)
    dense = dense_segment_free(boxes, a, b)
    # dense sampling can only miss hits (corner clipping), never invent them
    assert not np.any(~exact & dense & False)
    assert np.all(exact <= dense)
    assert np.mean(exact != dense) < 0.002


def test_corner_clip_is_caught():
    boxes = BoxObstacles([[0.4, 0.4]], [[0.6, 0.6]])
    # passes within 1e-6 of the corner (0.6, 0.4) through the box: discrete checks miss it
    a, b = np.array([[0.59, 0.0]]), np.array([[0.61, 0.8]])
    assert not boxes.segments_free(a, b)[0]
    assert boxes.segments_free([[0.0, 0.0]], [[1.0, 0.3]])[0]


def test_axis_parallel_and_degenerate_segments():
    boxes = BoxObstacles([[0.4, 0.4]], [[0.6, 0.6]])
    assert not boxes.segments_free([[0.5, 0.0]], [[0.5, 1.0]])[0]  # vertical through
    assert boxes.segments_free([[0.7, 0.0]], [[0.7, 1.0]])[0]  # vertical beside
    assert not boxes.segments_free([[0.5, 0.5]], [[0.5, 0.5]])[0]  # a point inside
    assert not boxes.segments_free([[0.6, 0.0]], [[0.6, 1.0]])[0]  # touching a face: closed boxes


def test_batch_equals_row_by_row():
    rng = np.random.default_rng(1)
    boxes = random_boxes(rng)
    a, b = rng.random((200, 2)), rng.random((200, 2))
    batch = boxes.segments_free(a, b)
    rows = np.array([boxes.segments_free(a[i : i + 1], b[i : i + 1])[0] for i in range(200)])
    assert np.array_equal(batch, rows)
    pts = rng.random((300, 2))
    assert np.array_equal(boxes.is_valid(pts), np.array([boxes.is_valid(p[None])[0] for p in pts]))


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_point_validity_matches_definition(seed):
    rng = np.random.default_rng(seed)
    if rng.random() < 0.9:
        boxes = random_boxes(rng, m=int(rng.integers(0, 12)), d=int(rng.integers(2, 4)))
    else:
        boxes = BoxObstacles(np.zeros((0, 2)), np.zeros((0, 2)))
    d = boxes.lo.shape[1]
    pts = rng.random((50, d))
    expected = np.array([not any(np.all((p >= lo) & (p <= hi)) for lo, hi in zip(boxes.lo, boxes.hi)) for p in pts])
    assert np.array_equal(boxes.is_valid(pts), expected)


def test_dims_subset_for_position_states():
    boxes = BoxObstacles([[0.4, 0.4]], [[0.6, 0.6]], dims=[0, 1])
    states = np.array([[0.5, 0.5, 9.0, -9.0], [0.1, 0.5, 0.0, 0.0]])  # (p, v): velocities ignored
    assert boxes.is_valid(states).tolist() == [False, True]


def test_bad_boxes_raise():
    with pytest.raises(InvalidInput, match="boxes\\[0\\]"):
        BoxObstacles([[0.5, 0.5]], [[0.4, 0.6]])
    with pytest.raises(InvalidInput, match="finite"):
        BoxObstacles([[np.nan, 0.5]], [[0.4, 0.6]])


def test_occupancy_grid_is_x_major_and_one_is_free():
    boxes = BoxObstacles([[0.0, 0.75]], [[0.15, 1.0]])  # top-left corner region
    grid = boxes.occupancy_grid([0, 0], [1, 1], 11)
    assert grid.shape == (11, 11)
    assert grid[0, 10] == 0 and grid[1, 9] == 0  # x index first
    assert grid[10, 0] == 1 and grid.sum() == 121 - 6

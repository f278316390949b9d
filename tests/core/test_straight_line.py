"""The straight line's neighbour graph (compiled pair lengths and CSR fill) against brute force."""

import numpy as np
import pytest

from planners.core import budget
from planners.core.budget import Budget
from planners.core.connection import BLOCKED_GRAPH_STATES, StraightLine
from planners.core.graph import NeighborGraph


@pytest.mark.parametrize("d", [1, 2, 3, 6])
def test_graph_is_every_pair_within_the_radius_with_its_length(d):
    rng = np.random.default_rng(d)
    x = np.vstack([rng.random((300, d)), 0.5 + 0.02 * rng.standard_normal((100, d))])   # uniform and a crowd
    r = 0.25 if d > 2 else 0.1
    g = StraightLine(d).neighbor_graph(x, r)
    dist = np.sqrt(((x[:, None] - x[None]) ** 2).sum(axis=2))              # brute force, every ordered pair
    i, j = np.nonzero((dist <= r) & ~np.eye(len(x), dtype=bool))
    want = dict(zip(zip(i.tolist(), j.tolist()), dist[i, j].tolist()))
    got = dict(zip(zip(g.sources().tolist(), g.indices.tolist()), g.costs.tolist()))
    assert got.keys() == want.keys() and g.n_edges == len(want)
    assert all(abs(got[e] - want[e]) <= 1e-12 for e in want)
    assert g.indptr[0] == 0 and (np.diff(g.indptr) >= 0).all() and g.indptr[-1] == g.n_edges


def test_graph_equals_the_edge_list_construction_edge_for_edge():
    """Same CSR, in the same order, as ``NeighborGraph.from_edges`` over both directions of the pairs."""
    from scipy.spatial import cKDTree
    rng = np.random.default_rng(0)
    x = rng.random((500, 2))
    pairs = cKDTree(x).query_pairs(0.08, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    c = np.linalg.norm(x[j] - x[i], axis=1)
    want = NeighborGraph.from_edges(500, np.concatenate([i, j]), np.concatenate([j, i]), np.concatenate([c, c]))
    got = StraightLine(2).neighbor_graph(x, 0.08)
    np.testing.assert_array_equal(got.indptr, want.indptr)
    np.testing.assert_array_equal(got.indices, want.indices)
    np.testing.assert_allclose(got.costs, want.costs, rtol=1e-15)


def test_small_inputs_and_the_blocked_path_under_a_deadline():
    line = StraightLine(2)
    assert line.neighbor_graph(np.zeros((0, 2)), 0.1).n_edges == 0
    assert line.neighbor_graph(np.zeros((1, 2)), 0.1).indptr.tolist() == [0, 0]
    assert line.neighbor_graph(np.array([[0.0, 0.0], [1.0, 0.0]]), 0.5).n_edges == 0
    x = np.random.default_rng(1).random((BLOCKED_GRAPH_STATES + 10, 2))
    plain = line.neighbor_graph(x, 0.004)
    with budget.deadline(Budget(60.0)):                          # the blocked query: the same edges
        blocked = line.neighbor_graph(x, 0.004)
    assert plain.n_edges == blocked.n_edges > 0
    key = lambda g: np.sort(g.sources() * len(x) + g.indices)  # noqa: E731
    np.testing.assert_array_equal(key(plain), key(blocked))

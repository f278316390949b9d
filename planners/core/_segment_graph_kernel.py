"""Compiled neighbour graphs of straight segments: pair lengths and the symmetric CSR fill in one pass.

The KD-tree gives the unordered pairs ``i < j`` within the radius; this kernel
computes each pair's Euclidean length once and writes both directed edges straight
into CSR arrays, in the order ``NeighborGraph.from_edges`` would give for the
edge lists ``[i, j] -> [j, i]`` (the same edges in the same order; the lengths are
summed coordinate by coordinate, so in d >= 3 they can differ from ``numpy.einsum``'s
by an ulp or two), without the edge lists' temporaries.

Example:
    >>> import numpy as np
    >>> from planners.core._segment_graph_kernel import segment_graph
    >>> x = np.array([[0.0, 0.0], [0.3, 0.4], [1.0, 0.0]])
    >>> indptr, indices, costs = segment_graph(3, np.array([0, 0]), np.array([1, 2]), x)
    >>> indptr.tolist(), indices.tolist(), costs.tolist()
    ([0, 2, 3, 4], [1, 2, 0, 0], [0.5, 1.0, 0.5, 1.0])
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["segment_graph", "warm_up"]


@njit(cache=True)
def _lengths(i, j, states):
    out = np.empty(i.size)
    d = states.shape[1]
    for e in range(i.size):
        a, b = i[e], j[e]
        s = 0.0
        for k in range(d):
            t = states[b, k] - states[a, k]
            s += t * t
        out[e] = np.sqrt(s)
    return out


@njit(cache=True)
def _fill(n, i, j, length):
    """CSR of the pairs in both directions: first every ``i -> j`` in pair order, then every ``j -> i``."""
    indptr = np.zeros(n + 1, dtype=np.int64)
    for e in range(i.size):
        indptr[i[e] + 1] += 1
        indptr[j[e] + 1] += 1
    for v in range(n):
        indptr[v + 1] += indptr[v]
    fill = indptr[:-1].copy()
    m = indptr[n]
    indices = np.empty(m, dtype=np.int64)
    costs = np.empty(m, dtype=np.float64)
    for e in range(i.size):
        k = fill[i[e]]
        indices[k] = j[e]
        costs[k] = length[e]
        fill[i[e]] = k + 1
    for e in range(i.size):
        k = fill[j[e]]
        indices[k] = i[e]
        costs[k] = length[e]
        fill[j[e]] = k + 1
    return indptr, indices, costs


@njit(cache=True)
def _segment_graph(n, i, j, states):
    return _fill(n, i, j, _lengths(i, j, states))


def segment_graph(n: int, i: np.ndarray, j: np.ndarray, states: np.ndarray):
    """``(indptr, indices, costs)`` of both directions of every pair ``i[e] - j[e]``, Euclidean costs."""
    return _segment_graph(int(n), _ints(i), _ints(j), np.ascontiguousarray(states, dtype=np.float64))


def _ints(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.int64)


_warm = False


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernels once per process."""
    global _warm
    if not _warm:
        x = np.zeros((2, 1))
        i, j = np.zeros(1, dtype=np.int64), np.ones(1, dtype=np.int64)
        segment_graph(2, i, j, x)
        _warm = True

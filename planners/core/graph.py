"""Neighbour graphs in compressed sparse row form, shared by every planner.

``NeighborGraph`` holds directed edges ``i -> j`` with their connection costs:
the edges of node ``i`` are ``indices[indptr[i]:indptr[i+1]]``. For a symmetric
connection model the graph holds both directions.

Example:
    >>> import numpy as np
    >>> from planners.core.graph import NeighborGraph
    >>> g = NeighborGraph.from_edges(3, np.array([0, 1]), np.array([1, 2]), np.array([1.0, 2.0]))
    >>> g.neighbors(0).tolist(), g.sources().tolist()
    ([1], [0, 1])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from planners.core.validation import c_array


@njit(cache=True)
def _csr_fill(n, src, dst, costs):
    """Counting sort of edges by source (stable): O(n + e)."""
    indptr = np.zeros(n + 1, dtype=np.int64)
    for s in src:
        indptr[s + 1] += 1
    for i in range(n):
        indptr[i + 1] += indptr[i]
    fill = indptr[:-1].copy()
    indices = np.empty(src.size, dtype=np.int64)
    out_costs = np.empty(src.size, dtype=np.float64)
    for e in range(src.size):
        k = fill[src[e]]
        indices[k] = dst[e]
        out_costs[k] = costs[e]
        fill[src[e]] = k + 1
    return indptr, indices, out_costs


_warm = False


def warm_up() -> None:
    """Compile (or load from numba's cache) the CSR kernel once per process, on inputs of the types used.

    Example:
        >>> from planners.core import graph
        >>> graph.warm_up()
        >>> len(graph._csr_fill.signatures)
        1
    """
    global _warm
    if not _warm:
        _csr_fill(2, np.zeros(1, dtype=np.int64), np.ones(1, dtype=np.int64), np.ones(1))
        _warm = True


@dataclass(frozen=True)
class NeighborGraph:
    """Directed edges with costs, CSR layout.

    Attributes:
        n: number of nodes.
        indptr: shape (n + 1,), row pointers.
        indices: shape (e,), edge targets, sorted by source.
        costs: shape (e,), connection cost of each edge.
    """

    n: int
    indptr: np.ndarray
    indices: np.ndarray
    costs: np.ndarray

    @classmethod
    def from_edges(cls, n: int, src: np.ndarray, dst: np.ndarray, costs: np.ndarray) -> NeighborGraph:
        """Build from edge lists (any order; edges of one source keep their given order)."""
        src = c_array(src, np.int64)
        dst = c_array(dst, np.int64)
        costs = c_array(costs, np.float64)
        indptr, indices, out_costs = _csr_fill(int(n), src, dst, costs)
        return cls(int(n), indptr, indices, out_costs)

    @property
    def n_edges(self) -> int:
        return int(self.indices.size)

    def sources(self) -> np.ndarray:
        """Source node of every edge, shape (e,)."""
        return np.repeat(np.arange(self.n, dtype=np.int64), np.diff(self.indptr))

    def neighbors(self, i: int) -> np.ndarray:
        """Targets of the edges leaving node ``i``."""
        return self.indices[self.indptr[i] : self.indptr[i + 1]]

    def edge_costs(self, i: int) -> np.ndarray:
        """Costs of the edges leaving node ``i``."""
        return self.costs[self.indptr[i] : self.indptr[i + 1]]

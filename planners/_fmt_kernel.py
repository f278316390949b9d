"""The numba kernel of FMT*: lazy dynamic programming over CSR neighbour arrays.

Kept apart from :mod:`planners.fmt` so the algorithm there reads as the paper
writes it. The kernel runs expansions until it needs edges whose validity is
unknown, hits the goal, empties the open set, or reaches ``max_expansions``; it
then returns a code and the planner (in Python) checks the requested edges in
one batched call and resumes it. Nothing in here knows about geometry.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planners.core.boxes import segment_free_one

UNVISITED, OPEN, CLOSED = 0, 1, 2
EDGE_UNKNOWN, EDGE_FREE, EDGE_BLOCKED = 0, 1, 2
DONE_GOAL, DONE_EMPTY, NEED_CHECKS, PAUSED = 0, 1, 2, 3


@njit(cache=True)
def _region_push(keys, edges, base, size, key, edge):
    """Push (key, edge) on the binary min-heap stored at ``keys[base:base + size]``; returns the new size.

    One heap code for both uses: the open set (base 0, payload = node) and each node's
    candidate parents (base = its region, payload = forward-edge id)."""
    i = size
    keys[base + i] = key
    edges[base + i] = edge
    while i > 0:
        p = (i - 1) >> 1
        if keys[base + p] <= keys[base + i]:
            break
        keys[base + p], keys[base + i] = keys[base + i], keys[base + p]
        edges[base + p], edges[base + i] = edges[base + i], edges[base + p]
        i = p
    return size + 1


@njit(cache=True)
def _region_pop(keys, edges, base, size):
    """Drop the top of the heap at ``keys[base:base + size]``; returns the new size."""
    size -= 1
    keys[base] = keys[base + size]
    edges[base] = edges[base + size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        c = left
        if left + 1 < size and keys[base + left + 1] < keys[base + left]:
            c = left + 1
        if keys[base + i] <= keys[base + c]:
            break
        keys[base + c], keys[base + i] = keys[base + i], keys[base + c]
        edges[base + c], edges[base + i] = edges[base + i], edges[base + c]
        i = c
    return size


@njit(cache=True)
def offer_edges(y, fwd_ptr, fwd_idx, fwd_cost, cost, status, cand_ptr, cand_key, cand_edge, cand_size):
    """Node ``y`` has just opened: offer its edges y -> x to every unvisited x's candidate heap."""
    for a in range(fwd_ptr[y], fwd_ptr[y + 1]):
        x = fwd_idx[a]
        if status[x] == UNVISITED:
            cand_size[x] = _region_push(cand_key, cand_edge, cand_ptr[x], cand_size[x], cost[y] + fwd_cost[a], a)


@njit(cache=True)
def _best_open_parent(x, edge_src, status, cand_ptr, cand_key, cand_edge, cand_size):
    """Cheapest open y with an edge y -> x: (cost-to-come through it, forward-edge id or -1).

    x's candidate heap holds every edge offered by a node when it opened; closed
    nodes never reopen, so their entries are dropped for good as they surface.
    """
    base = cand_ptr[x]
    size = cand_size[x]
    while size > 0 and status[edge_src[cand_edge[base]]] == CLOSED:
        size = _region_pop(cand_key, cand_edge, base, size)
    cand_size[x] = size
    if size == 0:
        return np.inf, -1
    return cand_key[base], cand_edge[base]


@njit(cache=True)
def fmt_expand(fwd_ptr, fwd_idx, fwd_cost, edge_src, edge_state, cost, parent, status, is_goal,
               heap_keys, heap_ids, cand_ptr, cand_key, cand_edge, cand_size, counters, pending, max_expansions,
               inline, points, box_lo, box_hi):
    """Run FMT* expansions.

    ``counters`` holds [z, heap_size, expansions, inline edge checks]; ``pending``
    receives forward-edge ids whose validity is needed. Every unvisited node x
    keeps a min-heap of the edges y -> x offered by open nodes y, keyed by
    ``cost[y] + c(y, x)`` (the region ``cand_ptr[x] .. cand_ptr[x] + in-degree``
    of ``cand_key``/``cand_edge``), so finding x's best open parent costs a heap
    pop per closed node instead of a scan of all its neighbours: the work is
    O(E log E) rather than the sum of squared degrees, which matters where
    learned samples crowd. With ``inline`` set, straight edges are checked here,
    exactly, against the boxes ``box_lo``/``box_hi`` in the workspace coordinates
    ``points`` (n, k), and nothing is ever pending. Returns (code, number of pending edges).
    """
    z = counters[0]
    size = counters[1]
    done = 0
    while True:
        if is_goal[z]:
            counters[0] = z
            counters[1] = size
            return DONE_GOAL, 0
        # pass 1: best open parent of every unvisited forward neighbour of z; unknown edges?
        n_pending = 0
        for a in range(fwd_ptr[z], fwd_ptr[z + 1]):
            x = fwd_idx[a]
            if status[x] != UNVISITED:
                continue
            best, best_e = _best_open_parent(x, edge_src, status, cand_ptr, cand_key, cand_edge, cand_size)
            if best_e >= 0 and edge_state[best_e] == EDGE_UNKNOWN:
                if inline:
                    free = segment_free_one(points[edge_src[best_e]], points[x], box_lo, box_hi)
                    edge_state[best_e] = EDGE_FREE if free else EDGE_BLOCKED
                    counters[3] += 1
                else:
                    pending[n_pending] = best_e
                    n_pending += 1
        if n_pending > 0:
            counters[0] = z
            counters[1] = size
            return NEED_CHECKS, n_pending
        # pass 2: connect (all needed edges are known now; the open set has not changed)
        new_start = size
        for a in range(fwd_ptr[z], fwd_ptr[z + 1]):
            x = fwd_idx[a]
            if status[x] != UNVISITED:
                continue
            best, best_e = _best_open_parent(x, edge_src, status, cand_ptr, cand_key, cand_edge, cand_size)
            if best_e >= 0 and edge_state[best_e] == EDGE_FREE:
                cost[x] = best
                parent[x] = edge_src[best_e]
                # x joins H_new: mark after the loop so it is not a parent in this round
                heap_ids[size] = x
                heap_keys[size] = best
                size += 1
        # H <- (H ∪ H_new) \ {z}; each new open node offers its edges to the unvisited
        n_new = size - new_start
        size = new_start
        for k in range(n_new):
            status[heap_ids[new_start + k]] = OPEN
        for k in range(n_new):
            x = heap_ids[new_start + k]  # slots above ``size`` are not touched by the pushes
            key = heap_keys[new_start + k]
            offer_edges(x, fwd_ptr, fwd_idx, fwd_cost, cost, status, cand_ptr, cand_key, cand_edge, cand_size)
            size = _region_push(heap_keys, heap_ids, 0, size, key, x)
        status[z] = CLOSED
        counters[2] += 1
        done += 1
        if size == 0:
            counters[0] = z
            counters[1] = 0
            return DONE_EMPTY, 0
        z = heap_ids[0]
        size = _region_pop(heap_keys, heap_ids, 0, size)
        if done >= max_expansions:
            counters[0] = z
            counters[1] = size
            return PAUSED, 0


_warm = False


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernel once per process, on a two-node graph.

    Every argument has the type :meth:`planners.fmt.FMTStar.solve` passes (int64
    CSR arrays, int8 states, C-contiguous float64 points and boxes), so the
    specialisation compiled here is the one the planner runs, outside its clock.

    Example:
        >>> from planners import _fmt_kernel
        >>> _fmt_kernel.warm_up()
        >>> len(_fmt_kernel.fmt_expand.signatures)
        1
    """
    global _warm
    if _warm:
        return
    ptr = np.array([0, 1, 2], dtype=np.int64)
    idx = np.array([1, 0], dtype=np.int64)
    costs = np.ones(2)
    src = np.array([0, 1], dtype=np.int64)
    cost = np.array([0.0, np.inf])
    status = np.array([OPEN, UNVISITED], dtype=np.int8)
    cand_ptr = np.array([0, 1, 2], dtype=np.int64)
    cand_key, cand_edge, cand_size = np.zeros(2), np.zeros(2, dtype=np.int64), np.zeros(2, dtype=np.int64)
    offer_edges(0, ptr, idx, costs, cost, status, cand_ptr, cand_key, cand_edge, cand_size)
    fmt_expand(ptr, idx, costs, src, np.zeros(2, dtype=np.int8), cost, np.full(2, -1, dtype=np.int64), status,
               np.array([False, True]), np.zeros(3), np.zeros(3, dtype=np.int64), cand_ptr, cand_key, cand_edge,
               cand_size, np.zeros(4, dtype=np.int64), np.zeros(2, dtype=np.int64), 256, True,
               np.array([[0.0, 0.0], [1.0, 0.0]]), np.full((1, 2), 5.0), np.full((1, 2), 6.0))
    _warm = True

"""The numba kernel of RRT*: an incremental k-d tree, steering, near sets, lazy parent choice and rewiring.

Kept apart from :mod:`planners.rrt_star` so the algorithm there reads as the paper
writes it. The tree lives in flat arrays the planner owns and grows:
``states`` (cap, d), ``cost`` (cost-to-come), ``edge`` (cost of the edge from the
parent) and ``link`` (cap, 7) int64 with the columns :data:`PARENT`,
:data:`CHILD` (first child), :data:`NEXT` / :data:`PREV` (siblings),
:data:`LEFT` / :data:`RIGHT` (k-d children) and :data:`AXIS` (the k-d split
coordinate). Every tree node is also a k-d node: insertion walks down from the
root and splits on the coordinates in turn, which keeps the tree balanced in
expectation for random insertion orders (RRT*'s nodes come from random samples).
Costs are Euclidean lengths (``StraightLine``), summed in coordinate order.

:func:`grow` runs whole batches of steering targets with exact straight-segment
checks among boxes inline; the planner drives :func:`steer`, :func:`near_set`
and :func:`add_node` one target at a time for any other validator, checking the
near set's edges in one batched call. Both give the same tree.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planners.core.boxes import segment_free_one

PARENT, CHILD, NEXT, PREV, LEFT, RIGHT, AXIS = 0, 1, 2, 3, 4, 5, 6
LINKS = 7
EDGE_UNKNOWN, EDGE_FREE, EDGE_BLOCKED = 0, 1, 2


@njit(cache=True)
def _dist(a, b):
    """Euclidean length of b - a, summed in coordinate order (as ``StraightLine.costs``)."""
    s = 0.0
    for c in range(a.shape[0]):
        t = b[c] - a[c]
        s += t * t
    return math.sqrt(s)


@njit(cache=True)
def kd_insert(states, link, i):
    """Hang node ``i`` (its state already in ``states[i]``) under the k-d tree rooted at node 0."""
    link[i, LEFT] = -1
    link[i, RIGHT] = -1
    if i == 0:
        link[0, AXIS] = 0
        return
    j = 0
    while True:
        s = link[j, AXIS]
        side = LEFT if states[i, s] < states[j, s] else RIGHT
        if link[j, side] < 0:
            link[j, side] = i
            break
        j = link[j, side]
    link[i, AXIS] = (link[j, AXIS] + 1) % states.shape[1]


@njit(cache=True)
def kd_nearest(states, link, q, stack, bound):
    """Index of the tree node nearest to ``q`` (branch and bound; ``stack``/``bound``: scratch of size cap + 1)."""
    best2 = np.inf
    best = -1
    top = 1
    stack[0] = 0
    bound[0] = 0.0
    while top > 0:
        top -= 1
        j = stack[top]
        b = bound[top]
        if b >= best2:
            continue
        d2 = 0.0
        for c in range(q.shape[0]):
            t = q[c] - states[j, c]
            d2 += t * t
        if d2 < best2:
            best2 = d2
            best = j
        s = link[j, AXIS]
        diff = q[s] - states[j, s]
        near, far = (link[j, LEFT], link[j, RIGHT]) if diff < 0 else (link[j, RIGHT], link[j, LEFT])
        far_bound = max(b, diff * diff)
        if far >= 0 and far_bound < best2:  # pushed first, visited after the near side
            stack[top] = far
            bound[top] = far_bound
            top += 1
        if near >= 0:
            stack[top] = near
            bound[top] = b
            top += 1
    return best


@njit(cache=True)
def kd_within(states, link, q, radius, stack, out_idx, out_d):
    """Tree nodes within Euclidean ``radius`` of ``q``: their count m, indices and distances in ``out_*[:m]``."""
    m = 0
    slack = radius * (1.0 + 1e-9)  # prune only what is surely outside (the distance test below is exact)
    top = 1
    stack[0] = 0
    while top > 0:
        top -= 1
        j = stack[top]
        d = _dist(states[j], q)
        if d <= radius:
            out_idx[m] = j
            out_d[m] = d
            m += 1
        s = link[j, AXIS]
        diff = q[s] - states[j, s]
        if link[j, LEFT] >= 0 and diff < slack:
            stack[top] = link[j, LEFT]
            top += 1
        if link[j, RIGHT] >= 0 and diff > -slack:
            stack[top] = link[j, RIGHT]
            top += 1
    return m


@njit(cache=True)
def steer(states, link, n, target, step, stack, bound, x_new):
    """Nearest node to ``target`` and the state ``x_new`` at most ``step`` from it towards ``target``.

    Returns the nearest node, or -1 when the target coincides with it (nothing to add).
    """
    nearest = kd_nearest(states[:n], link, target, stack, bound)
    gap = _dist(target, states[nearest])
    if not gap > 0:
        return -1
    if gap > step:  # the point at fraction step / gap of the segment
        f = step / gap
        for c in range(target.shape[0]):
            x_new[c] = states[nearest, c] + f * (target[c] - states[nearest, c])
    else:
        x_new[:] = target
    return nearest


@njit(cache=True)
def near_set(states, link, n, x_new, radius, nearest, stack, near_idx, near_d):
    """Nodes within ``radius`` of ``x_new`` plus ``nearest``, in ascending index order; returns their count."""
    m = kd_within(states[:n], link, x_new, radius, stack, near_idx, near_d)
    has = False
    for k in range(m):
        if near_idx[k] == nearest:
            has = True
    if not has:
        near_idx[m] = nearest
        near_d[m] = _dist(states[nearest], x_new)
        m += 1
    order = np.argsort(near_idx[:m])
    near_idx[:m] = near_idx[:m][order]
    near_d[:m] = near_d[:m][order]
    return m


@njit(cache=True)
def _edge_free(k, near_idx, states, x_new, edge_ok, inline, box_lo, box_hi, counters):
    """Whether edge ``near_idx[k]`` - ``x_new`` is free: known in ``edge_ok``, or checked now (inline)."""
    if edge_ok[k] == EDGE_UNKNOWN and inline:
        free = segment_free_one(states[near_idx[k]], x_new, box_lo, box_hi)
        edge_ok[k] = EDGE_FREE if free else EDGE_BLOCKED
        counters[0] += 1
    return edge_ok[k] == EDGE_FREE


@njit(cache=True)
def _reparent(cost, edge, link, node, parent, edge_cost, sub):
    """Move ``node`` under ``parent`` and recompute the costs of its subtree from the edge costs."""
    old = link[node, PARENT]
    prev, nxt = link[node, PREV], link[node, NEXT]
    if prev >= 0:
        link[prev, NEXT] = nxt
    elif old >= 0:
        link[old, CHILD] = nxt
    if nxt >= 0:
        link[nxt, PREV] = prev
    head = link[parent, CHILD]
    link[node, NEXT] = head
    link[node, PREV] = -1
    if head >= 0:
        link[head, PREV] = node
    link[parent, CHILD] = node
    link[node, PARENT] = parent
    edge[node] = edge_cost
    cost[node] = cost[parent] + edge_cost
    top = 0
    c = link[node, CHILD]
    while c >= 0:
        sub[top] = c
        top += 1
        c = link[c, NEXT]
    while top > 0:
        top -= 1
        c = sub[top]
        cost[c] = cost[link[c, PARENT]] + edge[c]
        g = link[c, CHILD]
        while g >= 0:
            sub[top] = g
            top += 1
            g = link[g, NEXT]


@njit(cache=True)
def add_node(states, cost, edge, link, n, x_new, near_idx, near_d, m, edge_ok, inline, box_lo, box_hi, sub,
             counters):
    """Add ``x_new`` as node ``n`` under its cheapest free near node, then rewire the near set through it.

    Candidates are tried by cost-to-come through them (ties: lowest index), so only
    edges up to the first free one are checked; a near node is rewired when the path
    through the new node is cheaper, in ascending index order (an earlier rewire can
    lower a later node's cost), checking its edge only then. ``edge_ok[:m]`` holds
    edges already known (FREE/BLOCKED) or UNKNOWN, checked exactly here when
    ``inline``. Returns the new node, or -1 when no near edge is free.
    """
    via = np.empty(m)
    for k in range(m):
        via[k] = cost[near_idx[k]] + near_d[k]
    order = np.argsort(via, kind="mergesort")
    best = -1
    for k in order:
        if _edge_free(k, near_idx, states, x_new, edge_ok, inline, box_lo, box_hi, counters):
            best = k
            break
    if best < 0:
        return -1
    states[n] = x_new
    for col in (CHILD, NEXT, PREV):
        link[n, col] = -1
    link[n, PARENT] = -1
    _reparent(cost, edge, link, n, near_idx[best], near_d[best], sub)
    kd_insert(states, link, n)
    c_new = cost[n]
    for k in range(m):
        node = near_idx[k]
        if c_new + near_d[k] < cost[node]:
            if _edge_free(k, near_idx, states, x_new, edge_ok, inline, box_lo, box_hi, counters):
                _reparent(cost, edge, link, node, n, near_d[k], sub)
    return n


@njit(cache=True)
def _valid_state(x, low, high, box_lo, box_hi):
    """In the closed bounds and in no closed box."""
    for c in range(x.shape[0]):
        if x[c] < low[c] or x[c] > high[c]:
            return False
    for j in range(box_lo.shape[0]):
        inside = True
        for c in range(x.shape[0]):
            if x[c] < box_lo[j, c] or x[c] > box_hi[j, c]:
                inside = False
                break
        if inside:
            return False
    return True


@njit(cache=True)
def grow(states, cost, edge, link, n, targets, coef, inv_dim, step, low, high, box_lo, box_hi, stack, bound,
         near_idx, near_d, edge_ok, sub, counters, last_radius):
    """RRT* iterations for every row of ``targets``, checking states and edges against the boxes here.

    ``coef[i]`` is the radius coefficient of target i: the near-set radius is
    min(step, coef·(log N / N)^inv_dim) with N the tree size after the new node.
    ``counters`` holds [edge checks, state checks]; ``last_radius[0]`` receives the
    radius of the last valid new state. Returns the new tree size.
    """
    x_new = np.empty(states.shape[1])
    inline = n >= 0  # True, as a runtime bool: add_node keeps the one specialisation the planner's Python path uses
    for i in range(targets.shape[0]):
        nearest = steer(states, link, n, targets[i], step, stack, bound, x_new)
        if nearest < 0:
            continue
        counters[1] += 1
        if not _valid_state(x_new, low, high, box_lo, box_hi):
            continue
        big = max(n + 1, 2)
        radius = min(step, coef[i] * (math.log(big) / big) ** inv_dim)
        last_radius[0] = radius
        m = near_set(states, link, n, x_new, radius, nearest, stack, near_idx, near_d)
        edge_ok[:m] = EDGE_UNKNOWN
        if add_node(states, cost, edge, link, n, x_new, near_idx, near_d, m, edge_ok, inline, box_lo, box_hi, sub,
                    counters) >= 0:
            n += 1
    return n


_warm = False


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernel once per process, on a two-node tree.

    Every argument has the type :meth:`planners.rrt_star.RRTStar.solve` passes (C-contiguous
    float64 and int64 arrays, int8 edge states), so the specialisations compiled here are
    the ones the planner runs, outside its clock.

    Example:
        >>> from planners import _rrt_kernel
        >>> _rrt_kernel.warm_up()
        >>> len(_rrt_kernel.grow.signatures), len(_rrt_kernel.add_node.signatures)
        (1, 1)
    """
    global _warm
    if _warm:
        return
    cap, d = 4, 2
    states, cost, edge = np.zeros((cap, d)), np.zeros(cap), np.zeros(cap)
    link = np.full((cap, LINKS), -1, dtype=np.int64)
    kd_insert(states, link, 0)
    stack, bound = np.zeros(cap + 1, dtype=np.int64), np.zeros(cap + 1)
    near_idx, near_d = np.zeros(cap, dtype=np.int64), np.zeros(cap)
    edge_ok, sub = np.zeros(cap, dtype=np.int8), np.zeros(cap, dtype=np.int64)
    counters = np.zeros(2, dtype=np.int64)
    lo, hi, box = np.zeros(d), np.ones(d), np.full((1, d), 5.0)
    targets = np.array([[0.5, 0.0]])
    grow(states, cost, edge, link, 1, targets, np.ones(1), 0.5, 1.0, lo, hi, box, box + 1, stack, bound, near_idx,
         near_d, edge_ok, sub, counters, np.zeros(1))
    x_new = np.zeros(d)
    nearest = steer(states, link, 2, np.array([0.0, 0.5]), 1.0, stack, bound, x_new)
    m = near_set(states, link, 2, x_new, 1.0, nearest, stack, near_idx, near_d)
    edge_ok[:m] = EDGE_FREE
    add_node(states, cost, edge, link, 2, x_new, near_idx, near_d, m, edge_ok, False, box, box + 1, sub, counters)
    _warm = True

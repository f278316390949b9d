"""The numba kernel of the spacecraft's validity: arm kinematics, asteroids, self-collision, per state and per edge.

Kept apart from :mod:`lsd_envs.arms` (which states the model and holds the
numpy reference, :meth:`ArmsValidity.reference <lsd_envs.arms.ArmsValidity.reference>`)
as :mod:`lsd_envs._chain_kernel` is from the chain. The tests are the
reference's, in the same order, with the same strict inequalities; the
distances are exact (point–segment in closed form, segment–segment and
segment–box as in :mod:`lsd_envs._chain_kernel`). The edge kernel walks each
edge's states coarse to fine (every 2^L-th first) and stops at the first
invalid one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from lsd_envs._chain_kernel import _segment_box_distance, _segment_segment_distance

#: the links as (start, end) rows of the per-state points [mount_L, elbow_L, hand_L, mount_R, elbow_R, hand_R]
LINK_STARTS = (0, 1, 3, 4)


@njit(cache=True)
def _arm_points(x, half, l1, l2, pts):
    for arm in range(2):
        s = 1.0 if arm == 0 else -1.0
        alpha, b1, b2 = x[6 + 3 * arm], x[7 + 3 * arm], x[8 + 3 * arm]
        ca, sa = math.cos(alpha), math.sin(alpha)
        cb, sb = math.cos(b1), math.sin(b1)
        cp, sp = math.cos(b1 + b2), math.sin(b1 + b2)
        o = 3 * arm
        pts[o, 0] = x[0]
        pts[o, 1] = x[1] + s * half
        pts[o, 2] = x[2]
        pts[o + 1, 0] = pts[o, 0] - s * l1 * cb * sa
        pts[o + 1, 1] = pts[o, 1] + s * l1 * cb * ca
        pts[o + 1, 2] = pts[o, 2] + s * l1 * sb
        pts[o + 2, 0] = pts[o + 1, 0] - s * l2 * cp * sa
        pts[o + 2, 1] = pts[o + 1, 1] + s * l2 * cp * ca
        pts[o + 2, 2] = pts[o + 1, 2] + s * l2 * sp


@njit(cache=True)
def _point_segment_distance(pts, i, c0, c1, c2):
    """Distance from the point c to the segment pts[i] -> pts[i + 1]."""
    e0, e1, e2 = pts[i + 1, 0] - pts[i, 0], pts[i + 1, 1] - pts[i, 1], pts[i + 1, 2] - pts[i, 2]
    p0, p1, p2 = pts[i, 0] - c0, pts[i, 1] - c1, pts[i, 2] - c2
    ee = e0 * e0 + e1 * e1 + e2 * e2
    t = -(p0 * e0 + p1 * e1 + p2 * e2) / ee if ee > 0.0 else 0.0
    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    q0, q1, q2 = p0 + t * e0, p1 + t * e1, p2 + t * e2
    return math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)


@njit(cache=True)
def _valid(x, half, l1, l2, r, margin, lo, hi, asteroids, pts, box_lo, box_hi, knots):
    hm = half + margin
    for k in range(3):
        if x[k] - hm < lo[k] or x[k] + hm > hi[k]:
            return False
    _arm_points(x, half, l1, l2, pts)
    rr = r + margin
    for q in range(6):
        for k in range(3):
            if pts[q, k] < lo[k] + rr or pts[q, k] > hi[k] - rr:
                return False
    for a in range(asteroids.shape[0]):
        c0, c1, c2, rad = asteroids[a, 0], asteroids[a, 1], asteroids[a, 2], asteroids[a, 3]
        g0 = max(abs(c0 - x[0]) - half, 0.0)
        g1 = max(abs(c1 - x[1]) - half, 0.0)
        g2 = max(abs(c2 - x[2]) - half, 0.0)
        if math.sqrt(g0 * g0 + g1 * g1 + g2 * g2) <= rad + margin:
            return False
        for i in LINK_STARTS:
            if _point_segment_distance(pts, i, c0, c1, c2) <= rad + rr:
                return False
    for i in range(2):
        for j in range(3, 5):
            if _segment_segment_distance(pts, i, j) <= 2.0 * rr:
                return False
    for k in range(3):
        box_lo[0, k] = x[k] - half
        box_hi[0, k] = x[k] + half
    for i in (1, 4):  # the forearms against the body
        if _segment_box_distance(pts, i, box_lo, box_hi, 0, knots) <= r + 2.0 * margin:
            return False
    return True


@njit(cache=True)
def states_valid(x, half, l1, l2, r, margin, lo, hi, asteroids, out):
    """Validity of each state x[i] (n, 12) into out (n,) bool."""
    pts, box_lo, box_hi, knots = np.empty((6, 3)), np.empty((1, 3)), np.empty((1, 3)), np.empty(8)
    for i in range(x.shape[0]):
        out[i] = _valid(x[i], half, l1, l2, r, margin, lo, hi, asteroids, pts, box_lo, box_hi, knots)


@njit(cache=True)
def edges_valid(points, starts, half, l1, l2, r, margin, lo, hi, asteroids, out):
    """Whether every state of each edge e, ``points[starts[e]:starts[e + 1]]``, is valid: out (m,) bool.

    Coarse to fine within each edge (the ends, then every 2^L-th state, halving L), stopping at the first
    invalid state.
    """
    pts, box_lo, box_hi, knots = np.empty((6, 3)), np.empty((1, 3)), np.empty((1, 3)), np.empty(8)
    for e in range(starts.size - 1):
        first, count = starts[e], starts[e + 1] - starts[e]
        ok = True
        if count > 0:
            ok = _valid(points[first + count - 1], half, l1, l2, r, margin, lo, hi, asteroids, pts, box_lo,
                        box_hi, knots)
        top = 1
        while top * 2 < count:
            top *= 2
        j = 0
        while ok and j < count:          # every top-th state
            ok = _valid(points[first + j], half, l1, l2, r, margin, lo, hi, asteroids, pts, box_lo, box_hi, knots)
            j += top
        stride = top // 2
        while ok and stride >= 1:        # then the odd multiples of each smaller stride
            j = stride
            while ok and j < count:
                ok = _valid(points[first + j], half, l1, l2, r, margin, lo, hi, asteroids, pts, box_lo, box_hi,
                            knots)
                j += 2 * stride
            stride //= 2
        out[e] = ok

"""Exact distances between segments, points and axis-aligned boxes, batched (pure numpy).

The geometry of robots with extent among boxes: a disc or sphere of radius r
moving along a segment hits a box exactly when the segment comes within r of it
(the box grown by r with rounded corners); a capsule (a link of radius r) hits
a box when its axis segment does. :func:`segment_box_distances` is exact: the
squared distance from ``a + t (b - a)`` to a box is a convex piecewise quadratic
in t whose pieces change where a coordinate crosses a face plane, so its minimum
is at one of those breakpoints, an end, or a piece's stationary point, and every
candidate is evaluated.

Example:
    >>> import numpy as np
    >>> from planners.core.geometry import segment_box_distances, segment_segment_distances
    >>> lo, hi = np.array([[0.4, 0.4]]), np.array([[0.6, 0.6]])
    >>> segment_box_distances(np.array([[0.0, 0.7]]), np.array([[1.0, 0.7]]), lo, hi).round(6).tolist()
    [[0.1]]
    >>> segment_box_distances(np.array([[0.0, 0.0]]), np.array([[0.3, 0.3]]), lo, hi).round(6).tolist()
    [[0.141421]]
    >>> p = np.array([[0.0, 0.0, 0.0]]); q = np.array([[1.0, 0.0, 0.0]])
    >>> segment_segment_distances(p, q, np.array([[0.5, 0.2, -1.0]]), np.array([[0.5, 0.2, 1.0]])).round(6).tolist()
    [0.2]
"""

from __future__ import annotations

import numpy as np

__all__ = ["point_box_distances", "segment_box_distances", "segment_origin_distances", "segment_segment_distances"]


def point_box_distances(points, lo, hi) -> np.ndarray:
    """Euclidean distance from each point (n, k) to each closed box (m, k): (n, m), 0 inside."""
    p = np.asarray(points, dtype=np.float64)[:, None, :]
    gap = np.maximum(np.maximum(lo[None] - p, p - hi[None]), 0.0)
    return np.sqrt(np.einsum("nmk,nmk->nm", gap, gap))


def segment_box_distances(a, b, lo, hi, chunk: int = 4096) -> np.ndarray:
    """Exact distance from each segment ``a[i] -> b[i]`` (n, k) to each closed box (m, k): (n, m).

    Args:
        a, b: segment ends, shape (n, k).
        lo, hi: box corners, shape (m, k).
        chunk: segments handled per numpy pass (bounds memory).
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    n, m = a.shape[0], lo.shape[0]
    out = np.empty((n, m))
    for s in range(0, n, chunk):
        out[s:s + chunk] = _segment_box_chunk(a[s:s + chunk], b[s:s + chunk], lo, hi)
    return out


def _segment_box_chunk(a, b, lo, hi) -> np.ndarray:
    d = (b - a)[:, None, :]                                   # (n, 1, k)
    a3 = a[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo = (lo[None] - a3) / d                            # (n, m, k)
        t_hi = (hi[None] - a3) / d
    breaks = np.concatenate([t_lo, t_hi], axis=2)
    breaks = np.where(np.isfinite(breaks), np.clip(breaks, 0.0, 1.0), 0.0)
    n, m, _ = breaks.shape
    knots = np.sort(np.concatenate([breaks, np.zeros((n, m, 1)), np.ones((n, m, 1))], axis=2), axis=2)
    t0, t1 = knots[..., :-1], knots[..., 1:]                  # pieces (n, m, P)
    mid = 0.5 * (t0 + t1)
    p_mid = a3[:, :, None, :] + mid[..., None] * d[:, :, None, :]           # (n, m, P, k)
    below = p_mid < lo[None, :, None, :]
    above = p_mid > hi[None, :, None, :]
    # residual of each active coordinate: alpha + beta t
    target = np.where(below, lo[None, :, None, :], hi[None, :, None, :])
    active = below | above
    alpha = np.where(active, a3[:, :, None, :] - target, 0.0)
    beta = np.where(active, np.broadcast_to(d[:, :, None, :], alpha.shape), 0.0)
    num = -np.einsum("nmpk,nmpk->nmp", alpha, beta)
    den = np.einsum("nmpk,nmpk->nmp", beta, beta)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_star = np.where(den > 0, num / den, mid)
    t_star = np.clip(t_star, t0, t1)
    cand = np.concatenate([t_star, knots], axis=2)           # (n, m, C)
    pts = a3[:, :, None, :] + cand[..., None] * d[:, :, None, :]
    gap = np.maximum(np.maximum(lo[None, :, None, :] - pts, pts - hi[None, :, None, :]), 0.0)
    return np.sqrt(np.einsum("nmck,nmck->nmc", gap, gap).min(axis=2))


def segment_origin_distances(p, q) -> np.ndarray:
    """Distance from the origin to each segment ``p[i] -> q[i]`` (n, k): (n,).

    The least distance between two points moving linearly over the same interval
    (``p`` and ``q`` their differences at the start and the end).
    """
    p = np.asarray(p, dtype=np.float64)
    e = np.asarray(q, dtype=np.float64) - p
    ee = np.einsum("ij,ij->i", e, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(ee > 0, -np.einsum("ij,ij->i", p, e) / ee, 0.0)
    closest = p + np.clip(t, 0.0, 1.0)[:, None] * e
    return np.sqrt(np.einsum("ij,ij->i", closest, closest))


def segment_segment_distances(p0, p1, q0, q1) -> np.ndarray:
    """Least distance between segments ``p0[i] -> p1[i]`` and ``q0[i] -> q1[i]`` (n, k): (n,).

    The closest-point computation of Ericson, *Real-Time Collision Detection*, 5.1.9,
    with degenerate (point) segments handled.
    """
    p0 = np.asarray(p0, dtype=np.float64)
    q0 = np.asarray(q0, dtype=np.float64)
    d1 = np.asarray(p1, dtype=np.float64) - p0
    d2 = np.asarray(q1, dtype=np.float64) - q0
    r = p0 - q0
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    eps = 1e-300
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12 * np.maximum(a * e, eps), np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = np.where(e > eps, (b * s + f) / e, 0.0)
        s_lo = np.where(a > eps, np.clip(-c / a, 0.0, 1.0), 0.0)
        s_hi = np.where(a > eps, np.clip((b - c) / a, 0.0, 1.0), 0.0)
    s = np.where(t < 0.0, s_lo, np.where(t > 1.0, s_hi, s))
    t = np.clip(t, 0.0, 1.0)
    gap = (p0 + s[:, None] * d1) - (q0 + t[:, None] * d2)
    return np.sqrt(np.einsum("ij,ij->i", gap, gap))

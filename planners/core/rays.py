"""Exact, batched ray casting against axis-aligned boxes and the bounds (the slab method).

A ray from ``o`` along the unit direction ``u`` meets the closed box ``[lo, hi]``
for ``t`` in ``[max_i t_near_i, min_i t_far_i]`` where, per axis,
``t_near_i, t_far_i`` are the sorted ``(lo_i − o_i) / u_i, (hi_i − o_i) / u_i``
(an axis with ``u_i = 0`` constrains nothing when ``o_i`` is inside the slab and
excludes the box otherwise). The distance to the first obstacle or to the
boundary of the bounds box is what an RL policy senses (``rays`` observation).

Example:
    >>> import numpy as np
    >>> from planners.core.rays import ray_directions, ray_distances
    >>> dirs = ray_directions(2, 4)          # +x, +y, -x, -y
    >>> d = ray_distances([[0.2, 0.5]], dirs, [[0.4, 0.0]], [[0.6, 1.0]], [0, 0], [1, 1])
    >>> np.round(d, 6).tolist()
    [[0.2, 0.5, 0.2, 0.5]]
"""

from __future__ import annotations

import itertools

import numpy as np

from planners.errors import InvalidInput

__all__ = ["default_ray_count", "ray_directions", "ray_distances"]


def default_ray_count(dim: int) -> int:
    """K rays by default: 16 in 2-D, 26 in 3-D (the cube's neighbours), 2d otherwise (the axes)."""
    return {2: 16, 3: 26}.get(int(dim), 2 * int(dim))


def ray_directions(dim: int, count: int | None = None) -> np.ndarray:
    """``count`` fixed unit directions in ``dim`` dimensions, shape (count, dim).

    2-D: evenly spaced angles starting at +x. 3-D: the 26 directions to a cube's
    neighbours for ``count = 26``, else a Fibonacci sphere. Other dimensions: the
    ``2·dim`` signed axes (the only count allowed there).
    """
    dim = int(dim)
    count = default_ray_count(dim) if count is None else count
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InvalidInput("rays", "a positive number of rays", count)
    count = int(count)
    if dim == 2:
        angle = 2 * np.pi * np.arange(count) / count
        dirs = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        dirs[np.abs(dirs) < 1e-15] = 0.0
        return dirs
    if dim == 3 and count == 26:
        cube = np.array([c for c in itertools.product((-1, 0, 1), repeat=3) if any(c)], dtype=np.float64)
        return cube / np.linalg.norm(cube, axis=1, keepdims=True)
    if dim == 3:
        i = np.arange(count) + 0.5
        z = 1 - 2 * i / count
        r = np.sqrt(1 - z * z)
        phi = np.pi * (1 + 5**0.5) * i
        return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    if count != 2 * dim:
        raise InvalidInput("rays", f"{2 * dim} rays (the signed axes) in {dim}-D", count)
    return np.concatenate([np.eye(dim), -np.eye(dim)])


def _slab(origins, directions, lo, hi):
    """Entry and exit parameters of every ray in every box: (n, m, b) each (inf/−inf where missed)."""
    o = origins[:, None, None, :]          # (n, 1, 1, d)
    u = directions[None, :, None, :]       # (1, m, 1, d)
    lo, hi = lo[None, None], hi[None, None]  # (1, 1, b, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / u, (hi - o) / u
    parallel = u == 0
    inside = (o >= lo) & (o <= hi)
    near = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    far = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return near.max(axis=-1), far.min(axis=-1)


def ray_distances(origins, directions, lo, hi, low, high) -> np.ndarray:
    """Distance along each ray to the first closed box or to the bounds' boundary.

    Args:
        origins: ray origins, shape (n, d) (inside the bounds).
        directions: unit directions, shape (m, d).
        lo: box lower corners, shape (b, d) (b may be 0).
        hi: box upper corners, shape (b, d).
        low: lower bounds, shape (d,).
        high: upper bounds, shape (d,).

    Returns:
        (n, m) distances, 0 for an origin inside (or on) a box.
    """
    o = np.atleast_2d(np.asarray(origins, dtype=np.float64))
    u = np.atleast_2d(np.asarray(directions, dtype=np.float64))
    lo = np.asarray(lo, dtype=np.float64).reshape(-1, o.shape[1])
    hi = np.asarray(hi, dtype=np.float64).reshape(-1, o.shape[1])
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        exit_t = np.where(u[None] > 0, (high - o[:, None]) / u[None],
                          np.where(u[None] < 0, (low - o[:, None]) / u[None], np.inf))
    out = np.clip(exit_t.min(axis=-1), 0.0, None)
    if lo.shape[0]:
        near, far = _slab(o, u, lo, hi)
        hit = (near <= far) & (far >= 0)
        box_t = np.where(hit, np.maximum(near, 0.0), np.inf).min(axis=-1)
        out = np.minimum(out, box_t)
    return out

"""Axis-aligned box obstacles for point robots: the fast, exact, vectorized path.

States are points; obstacles are closed boxes ``lo <= p <= hi`` in the
workspace coordinates ``dims`` of the state (all coordinates for a geometric
problem, the positions of a double integrator). Segments are tested exactly
with the slab method, so no corner can be clipped between discrete checks.

Example:
    >>> import numpy as np
    >>> from planners.core.boxes import BoxObstacles
    >>> boxes = BoxObstacles([[0.4, 0.4]], [[0.6, 0.6]])
    >>> boxes.is_valid([[0.5, 0.5], [0.1, 0.1]]).tolist()
    [False, True]
    >>> boxes.segments_free([[0.1, 0.5], [0.1, 0.1]], [[0.9, 0.5], [0.9, 0.1]]).tolist()
    [False, True]
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planners.core.validation import c_array
from planners.errors import InvalidInput


@njit(cache=True)
def _points_in_boxes_kernel(pts, lo, hi, out):
    """out[i] = point i lies in some closed box."""
    n, k = pts.shape
    nb = lo.shape[0]
    for i in range(n):
        hit = False
        for j in range(nb):
            inside = True
            for c in range(k):
                v = pts[i, c]
                if v < lo[j, c] or v > hi[j, c]:
                    inside = False
                    break
            if inside:
                hit = True
                break
        out[i] = hit


@njit(cache=True)
def segment_free_one(pa, pb, lo, hi):
    """Slab test of the closed segment pa -> pb (k,) against every closed box (m, k)."""
    k = pa.shape[0]
    for j in range(lo.shape[0]):
        enter = 0.0
        leave = 1.0
        hit = True
        for c in range(k):
            p0 = pa[c]
            dlt = pb[c] - p0
            if dlt == 0.0:
                if p0 < lo[j, c] or p0 > hi[j, c]:
                    hit = False
                    break
            else:
                t1 = (lo[j, c] - p0) / dlt
                t2 = (hi[j, c] - p0) / dlt
                if t1 > t2:
                    t1, t2 = t2, t1
                enter = max(enter, t1)
                leave = min(leave, t2)
                if enter > leave:
                    hit = False
                    break
        if hit:
            return False
    return True


@njit(cache=True)
def _segments_free_kernel(pa, pb, lo, hi, out):
    """out[i] = segment i touches no box."""
    for i in range(pa.shape[0]):
        out[i] = segment_free_one(pa[i], pb[i], lo, hi)


_warm = False


def warm_up() -> None:
    """Compile (or load from numba's cache) the box kernels once per process, on tiny inputs.

    The inputs have the types every caller passes (C-contiguous, writable
    float64 points and corners, a bool output), so later calls reuse these
    specialisations and planners' clocks never include compilation.

    Example:
        >>> from planners.core import boxes
        >>> boxes.warm_up()
        >>> len(boxes._segments_free_kernel.signatures)
        1
    """
    global _warm
    if _warm:
        return
    pts, lo, hi = np.zeros((1, 2)), np.ones((1, 2)), np.full((1, 2), 2.0)
    _points_in_boxes_kernel(pts, lo, hi, np.zeros(1, dtype=bool))
    _segments_free_kernel(pts, pts.copy(), lo, hi, np.zeros(1, dtype=bool))
    _warm = True


class BoxObstacles:
    """A set of closed axis-aligned boxes, a validity checker for point states.

    Args:
        lo: lower corners, shape (m, k) (m may be 0).
        hi: upper corners, shape (m, k), ``hi >= lo``.
        dims: the state coordinates the boxes live in (default: the first k).
    """

    def __init__(self, lo, hi, dims=None):
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        if lo.ndim == 1 and lo.size == 0:
            lo = lo.reshape(0, 0 if dims is None else len(dims))
            hi = hi.reshape(lo.shape)
        if lo.ndim != 2 or lo.shape != hi.shape:
            raise InvalidInput("boxes", "lo and hi arrays of equal shape (m, k)", (lo.shape, hi.shape))
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise InvalidInput("boxes", "finite corners", np.stack([lo, hi], axis=1))
        if np.any(hi < lo):
            bad = np.flatnonzero(np.any(hi < lo, axis=1))[0]
            raise InvalidInput(f"boxes[{bad}]", "hi >= lo in every coordinate", np.stack([lo[bad], hi[bad]]))
        if dims is None:
            dims = np.arange(lo.shape[1])
        self.dims = np.asarray(dims, dtype=np.intp)
        if self.dims.size != lo.shape[1] and lo.shape[0] > 0:
            raise InvalidInput("boxes", f"corners with {self.dims.size} coordinates (dims)", lo.shape)
        self.lo = c_array(lo)  # the layout the kernels are compiled for
        self.hi = c_array(hi)

    @property
    def count(self) -> int:
        """Number of boxes m."""
        return int(self.lo.shape[0])

    def _points(self, states) -> np.ndarray:
        states = np.asarray(states, dtype=np.float64)
        identity = self.dims.size == states.shape[1] and np.array_equal(self.dims, np.arange(states.shape[1]))
        return states if identity else states[:, self.dims]

    def in_collision(self, states) -> np.ndarray:
        """Which states lie in (or on the surface of) some box: (n, d) -> (n,) bool."""
        pts = self._points(states)
        n = pts.shape[0]
        out = np.zeros(n, dtype=bool)
        if self.count == 0 or n == 0:
            return out
        _points_in_boxes_kernel(c_array(pts), self.lo, self.hi, out)
        return out

    def warm_up(self) -> None:
        """Compile the box kernels, once per process (:func:`warm_up`)."""
        warm_up()

    def is_valid(self, states) -> np.ndarray:
        """Which states are collision-free: (n, d) -> (n,) bool."""
        return ~self.in_collision(states)

    def segments_free(self, a, b) -> np.ndarray:
        """Exact test of straight segments ``a[i] -> b[i]`` against every box.

        Args:
            a: segment starts, shape (m, d).
            b: segment ends, shape (m, d).

        Returns:
            (m,) bool, True where the closed segment touches no closed box.
        """
        pa = self._points(a)
        pb = self._points(b)
        m = pa.shape[0]
        free = np.ones(m, dtype=bool)
        if self.count == 0 or m == 0:
            return free
        _segments_free_kernel(c_array(pa), c_array(pb), self.lo, self.hi, free)
        return free

    def occupancy_grid(self, low, high, cells: int = 11) -> np.ndarray:
        """Occupancy of a regular grid of points, 1 = free, as in the paper's code.

        The grid has ``cells`` points per axis at ``linspace(low, high, cells)``;
        the array is indexed ``[i0, i1, ...]`` with the first coordinate first
        (x-major), shape ``(cells,) * k``.
        """
        low = np.asarray(low, dtype=np.float64)
        high = np.asarray(high, dtype=np.float64)
        axes = [np.linspace(low[i], high[i], cells) for i in range(low.size)]
        mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, low.size)
        if self.count == 0:
            return np.ones((cells,) * low.size, dtype=np.float32)
        inside = np.all((mesh[:, None, :] >= self.lo) & (mesh[:, None, :] <= self.hi), axis=2).any(axis=1)
        return (~inside).astype(np.float32).reshape((cells,) * low.size)

    def __repr__(self) -> str:
        return f"BoxObstacles(count={self.count}, dims={self.dims.tolist()})"

"""Goal regions: membership tests and uniform draws, batched.

Example:
    >>> from planners.core.goal import BallGoal
    >>> goal = BallGoal([0.9, 0.9], radius=0.05)
    >>> goal.contains([[0.9, 0.93], [0.5, 0.5]]).tolist()
    [True, False]
    >>> goal.sample(4, rng=0).shape
    (4, 2)
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from planners.core.validation import RngLike, as_generator, as_state, positive
from planners.errors import InvalidInput


def first_accepted(draw, keep, k: int, tries: int) -> np.ndarray | None:
    """The first ``k`` states that ``keep`` leaves of batches from ``draw()``, (k, d); None when ``tries`` batches give fewer.

    ``draw()`` returns one batch (m, d); ``keep(batch)`` returns the rows it accepts, in order. The anchor
    (goal) states of a world are drawn this way, from the world's own stream.

    Example:
        >>> rng = np.random.default_rng(0)
        >>> first_accepted(lambda: rng.random((8, 2)), lambda b: b[b[:, 0] < 0.5], k=3, tries=4).shape
        (3, 2)
        >>> first_accepted(lambda: rng.random((8, 2)), lambda b: b[:0], k=1, tries=2) is None
        True
    """
    found, have = [], 0
    for _ in range(tries):
        batch = keep(draw())
        found.append(batch)
        have += len(batch)
        if have >= k:
            return np.concatenate(found)[:k]
    return None


class GoalRegion(ABC):
    """A set of goal states with a representative ``center`` state."""

    center: np.ndarray

    @property
    def dim(self) -> int:
        return int(self.center.size)

    @property
    def anchor_states(self) -> np.ndarray:
        """The goal states every planner adds to its samples, (k, d): ``center[None]`` unless a region holds
        several fixed ones (``goal_samples`` draws come on top of them)."""
        return self.center[None]

    @abstractmethod
    def contains(self, states) -> np.ndarray:
        """Which of ``states`` (n, d) lie in the region -> (n,) bool."""

    @abstractmethod
    def sample(self, n: int, rng: RngLike = None) -> np.ndarray:
        """``n`` states drawn uniformly from the region, shape (n, d)."""

    def contains_state(self, state) -> bool:
        """Single-state version of :meth:`contains`."""
        return bool(self.contains(np.asarray(state, dtype=np.float64)[None])[0])

    @abstractmethod
    def to_dict(self) -> dict:
        """JSON-ready description."""


class BallGoal(GoalRegion):
    """Closed Euclidean ball of ``radius`` around ``center`` in the coordinates ``dims``.

    Coordinates outside ``dims`` are unconstrained for :meth:`contains`; draws set
    them to the center's values.

    Args:
        center: goal state, shape (d,).
        radius: ball radius (> 0).
        dims: indices of the coordinates the ball constrains (default: all).
    """

    def __init__(self, center, radius: float, dims=None):
        center = np.asarray(center, dtype=np.float64)
        self.center = as_state(center, center.size if center.ndim == 1 else -1, "goal")
        self.radius = positive(radius, "goal_radius")
        if dims is None:
            dims = np.arange(self.center.size)
        dims = np.asarray(dims, dtype=np.intp)
        if dims.ndim != 1 or dims.size == 0 or np.any(dims < 0) or np.any(dims >= self.center.size):
            raise InvalidInput("goal dims", f"indices in [0, {self.center.size})", dims)
        self.dims = dims

    def contains(self, states) -> np.ndarray:
        states = np.asarray(states, dtype=np.float64)
        diff = (states[:, self.dims] - self.center[self.dims]) / self.radius  # in radii: no overflow, no underflow
        return np.einsum("ij,ij->i", diff, diff) <= 1.0

    def distance(self, states) -> np.ndarray:
        """Euclidean distance (in ``dims``) from each state to the ball, 0 inside."""
        states = np.asarray(states, dtype=np.float64)
        gap = np.linalg.norm(states[:, self.dims] - self.center[self.dims], axis=1) - self.radius
        return np.maximum(gap, 0.0)

    def sample(self, n: int, rng: RngLike = None) -> np.ndarray:
        gen = as_generator(rng)
        k = self.dims.size
        direction = gen.normal(size=(int(n), k))
        direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-300)
        r = self.radius * gen.random(int(n)) ** (1.0 / k)
        out = np.repeat(self.center[None], int(n), axis=0)
        out[:, self.dims] += direction * r[:, None]
        return out

    def surface_points(self, count: int) -> np.ndarray:
        """``count`` states spread over the ball's surface (in ``dims``), shrunk by 1 - 1e-9 to lie inside, (count, d).

        2-D: evenly spaced angles; 3-D: a Fibonacci sphere; higher: seeded normal draws.
        Coordinates outside ``dims`` are the center's.

        Example:
            >>> from planners.core import BallGoal
            >>> pts = BallGoal([0.5, 0.5], 0.1).surface_points(4)
            >>> pts.round(6).tolist()
            [[0.6, 0.5], [0.5, 0.6], [0.4, 0.5], [0.5, 0.4]]
            >>> bool(BallGoal([0.5, 0.5], 0.1).contains(pts).all())
            True
        """
        k, count = self.dims.size, int(count)
        if count <= 0:
            return np.zeros((0, self.center.size))
        if k == 2:
            ang = 2 * np.pi * np.arange(count) / count
            u = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        elif k == 3:
            i = np.arange(count) + 0.5
            z = 1 - 2 * i / count
            phi = np.pi * (1 + 5**0.5) * i
            rho = np.sqrt(1 - z**2)
            u = np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)
        else:
            u = np.random.default_rng(0).normal(size=(count, k))
            u /= np.linalg.norm(u, axis=1, keepdims=True)
        out = np.repeat(self.center[None], count, axis=0)
        out[:, self.dims] += self.radius * (1 - 1e-9) * u
        return out

    def to_dict(self) -> dict:
        return {"type": "ball", "center": self.center.tolist(), "radius": self.radius, "dims": self.dims.tolist()}

    def __repr__(self) -> str:
        return f"BallGoal(center={self.center.tolist()}, radius={self.radius})"


class BoxGoal(GoalRegion):
    """Axis-aligned box ``|x - center| <= tolerance`` (closed), a tolerance per coordinate.

    Args:
        center: goal state, shape (d,).
        tolerance: half-widths, shape (d,) or a scalar, each > 0 (``inf`` leaves a
            coordinate free; draws then keep the center's value).
    """

    def __init__(self, center, tolerance):
        center = np.asarray(center, dtype=np.float64)
        self.center = as_state(center, center.size if center.ndim == 1 else -1, "goal")
        tol = np.broadcast_to(np.asarray(tolerance, dtype=np.float64), self.center.shape).copy()
        if np.any(np.isnan(tol)) or np.any(tol <= 0):
            raise InvalidInput("goal_tolerance", "values > 0 (inf for a free coordinate)", tol)
        self.tolerance = tol

    def contains(self, states) -> np.ndarray:
        states = np.asarray(states, dtype=np.float64)
        return np.all(np.abs(states - self.center) <= self.tolerance, axis=1)

    def sample(self, n: int, rng: RngLike = None) -> np.ndarray:
        gen = as_generator(rng)
        width = np.where(np.isfinite(self.tolerance), self.tolerance, 0.0)
        return self.center + (2 * gen.random((int(n), self.dim)) - 1) * width

    def to_dict(self) -> dict:
        return {"type": "box", "center": self.center.tolist(), "tolerance": self.tolerance.tolist()}

    def __repr__(self) -> str:
        return f"BoxGoal(center={self.center.tolist()}, tolerance={self.tolerance.tolist()})"

"""Clearance of states: how far each lies from the nearest obstacle, batched.

:func:`state_clearance` is exact for box worlds (problems that carry their
``boxes``, in the coordinates ``boxes.dims``): the Euclidean distance from a
state's position to the nearest box or bounding face of those coordinates.
For any other problem it probes with the problem's own batched validity check:
the smallest step ``r`` along ± each state axis (``r`` a fraction of that axis's
extent, on a grid of ``probe_steps`` up to ``probe_reach``) whose displaced state
is invalid, ``probe_reach`` where none is; an upper bound on the exact
clearance, coarse by one grid step. Low clearance marks the states a plan
squeezes through (its bottlenecks): :func:`lsd.demonstrations.demonstration_states`
keeps those with ``phases="bottleneck"``.

Example:
    >>> import numpy as np
    >>> from planners.core import box_world_problem
    >>> from lsd.clearance import state_clearance
    >>> p = box_world_problem(([0, 0], [1, 1]), [([0.4, 0.4], [0.6, 0.6])], [0.1, 0.1], [0.9, 0.9], 0.05)
    >>> state_clearance(p, np.array([[0.5, 0.7], [0.3, 0.5], [0.5, 0.95]])).round(6).tolist()
    [0.1, 0.1, 0.05]
"""

from __future__ import annotations

import numpy as np

from planners.core.geometry import point_box_distances
from planners.core.validation import positive_int
from planners.errors import InvalidInput

__all__ = ["PROBE_REACH", "PROBE_STEPS", "state_clearance"]

#: the probe's largest step, as a fraction of each axis's extent
PROBE_REACH = 0.25
#: probe steps between 0 and the reach
PROBE_STEPS = 16


def _box_clearance(problem, states: np.ndarray) -> np.ndarray:
    boxes = problem.boxes
    dims = np.asarray(boxes.dims, dtype=np.intp)
    if dims.size == 0:
        dims = np.arange(states.shape[1])
    pos = states[:, dims]
    low, high = problem.space.low[dims], problem.space.high[dims]
    walls = np.minimum(pos - low, high - pos).min(axis=1)
    if boxes.count == 0:
        return np.maximum(walls, 0.0)
    near = point_box_distances(pos, np.asarray(boxes.lo, dtype=np.float64), np.asarray(boxes.hi, dtype=np.float64))
    return np.maximum(np.minimum(near.min(axis=1), walls), 0.0)


def _probed_clearance(problem, states: np.ndarray, reach: float, steps: int) -> np.ndarray:
    n, d = states.shape
    extent = problem.space.high - problem.space.low
    radii = reach * np.arange(1, steps + 1) / steps                                  # (J,) fractions
    axes = np.concatenate([np.eye(d), -np.eye(d)]) * extent[None, :]                 # (2d, d)
    probes = states[:, None, None, :] + radii[None, :, None, None] * axes[None, None]  # (n, J, 2d, d)
    ok = problem.is_valid(probes.reshape(-1, d)).reshape(n, steps, 2 * d).all(axis=2)  # (n, J)
    hit = ~ok
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), steps - 1)
    out = np.where(hit.any(axis=1), radii[first], reach)
    return np.where(problem.is_valid(states), out, 0.0)


def state_clearance(problem, states, *, probe_reach: float = PROBE_REACH, probe_steps: int = PROBE_STEPS) -> np.ndarray:
    """The clearance of each state (n, d) of ``problem``: (n,) float64, 0 for an invalid state (see the module docstring).

    Args:
        problem: a :class:`~planners.core.problem.PlanningProblem`.
        states: shape (n, d).
        probe_reach: the probe's largest step, a fraction of each axis's extent in (0, 1] (problems without boxes).
        probe_steps: the probe's steps up to the reach (problems without boxes).

    Raises:
        InvalidInput: states of another shape, or a bad probe setting.
    """
    states = np.asarray(states, dtype=np.float64)
    if states.ndim != 2 or states.shape[1] != problem.dim:
        raise InvalidInput("states", f"an array of shape (n, {problem.dim})", f"shape {states.shape}")
    if not (isinstance(probe_reach, (int, float)) and 0.0 < float(probe_reach) <= 1.0):
        raise InvalidInput("probe_reach", "a fraction in (0, 1]", probe_reach)
    probe_steps = positive_int(probe_steps, "probe_steps")
    if states.shape[0] == 0:
        return np.zeros(0)
    if problem.boxes is not None:
        valid = problem.is_valid(states)
        return np.where(valid, _box_clearance(problem, states), 0.0)
    return _probed_clearance(problem, states, float(probe_reach), probe_steps)

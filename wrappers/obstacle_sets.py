"""The exact obstacles as a CVAE's condition: a problem's boxes as a padded set (``lsd train --condition boxes``).

The env's conditioning vector ends with an occupancy grid (``problem.conditioning["occupancy"]``,
1 = free) that blurs every box edge by up to a cell. The ``boxes`` condition keeps the rest of the
vector (start, goal, ...) and puts, in the grid's place, the problem's boxes as a padded set of
``max_boxes`` slots, each ``[lo (k), hi (k), mask]`` (``k`` the boxes' coordinates; the mask 1 for a
box, 0 for an empty slot, whose corners are 0), for a model with a set encoder
(:class:`wrappers.learning.layers.SetEncoder`). A model records how its condition is built in
``metadata.condition`` (:func:`condition_record`); :func:`model_condition` builds it from a problem at
planning time, and refuses, naming the field, a problem it cannot be built from (no boxes, more boxes
than the model's slots, a conditioning vector of another size or without the problem's grid at its end).

Example:
    >>> import numpy as np
    >>> from planners.core import box_world_problem
    >>> from wrappers.obstacle_sets import box_condition, box_set
    >>> problem = box_world_problem(([0, 0], [1, 1]), [([0.4, 0.4], [0.6, 0.6])], [0.1, 0.1], [0.9, 0.9], 0.05)
    >>> s = box_set(problem, 3)          # 3 slots of [lo (2), hi (2), mask]
    >>> s.shape, s[0].astype(float).round(2).tolist(), s[:, -1].tolist()
    ((3, 5), [0.4, 0.4, 0.6, 0.6, 1.0], [1.0, 0.0, 0.0])
    >>> box_condition(np.array([0.1, 0.1, 0.9, 0.9]), problem, 3).shape    # no grid: start, goal, 3 x 5 slots
    (19,)
"""

from __future__ import annotations

import numpy as np

from planners.core.validation import positive_int
from planners.errors import InvalidInput

__all__ = ["CONDITIONS", "box_condition", "box_set", "condition_record", "grid_size", "model_condition",
           "obstacle_boxes", "read_condition"]

#: the condition kinds: the env's conditioning vector as it is, or its grid replaced by the boxes' set
CONDITIONS = ("vector", "boxes")


def grid_size(problem) -> int:
    """Entries of the occupancy grid at the end of the problem's conditioning vector (0 without one)."""
    occ = problem.conditioning.get("occupancy")
    return 0 if occ is None else int(np.asarray(occ).size)


def obstacle_boxes(problem) -> tuple[np.ndarray, np.ndarray] | None:
    """The problem's box obstacles as ``(lo, hi)``, each (m, k); None for a problem without boxes.

    A problem's ``boxes`` (boxes in its state coordinates) come first; a problem without them whose
    ``scene`` has a ``workspace`` and its ``boxes`` as (m, 2, k) corners (obstacles in a workspace the
    state moves a body through, as the chain's cubes around its links) gives those.
    """
    if problem.boxes is not None:
        return np.asarray(problem.boxes.lo), np.asarray(problem.boxes.hi)
    scene = getattr(problem, "scene", None)
    if not isinstance(scene, dict) or "workspace" not in scene or scene.get("boxes") is None:
        return None
    corners = np.asarray(scene["boxes"], dtype=np.float64)
    if corners.ndim != 3 or corners.shape[1] != 2:
        raise InvalidInput("problem.scene['boxes']", "(m, 2, k) box corners (lo, hi per box)",
                           f"shape {corners.shape}")
    return corners[:, 0], corners[:, 1]


def box_set(problem, max_boxes: int) -> np.ndarray:
    """The problem's boxes as a padded set, (max_boxes, 2k + 1) float32: ``[lo, hi, 1]`` per box, zeros after.

    Raises:
        InvalidInput: a problem without boxes, or with more than ``max_boxes``.
    """
    max_boxes = positive_int(max_boxes, "max_boxes")
    boxes = obstacle_boxes(problem)
    if boxes is None:
        raise InvalidInput("problem.boxes", "box obstacles (the 'boxes' condition is their set)",
                           f"a problem without boxes ({problem.name or type(problem).__name__})")
    lo, hi = boxes
    n, k = lo.shape
    if n > max_boxes:
        raise InvalidInput("problem.boxes", f"at most {max_boxes} boxes (the model's set slots)", f"{n} boxes")
    out = np.zeros((max_boxes, 2 * k + 1), dtype=np.float32)
    out[:n, :k], out[:n, k : 2 * k], out[:n, -1] = lo, hi, 1.0
    return out


def box_condition(conditioning, problem, max_boxes: int) -> np.ndarray:
    """``conditioning`` (the env's vector) with its trailing occupancy grid replaced by :func:`box_set`, float32.

    Raises:
        InvalidInput: a vector whose last entries are not the problem's grid, or a problem :func:`box_set` refuses.
    """
    y = np.asarray(conditioning, dtype=np.float32).ravel()
    g = grid_size(problem)
    if g:
        grid = np.asarray(problem.conditioning["occupancy"], dtype=np.float32).ravel()
        if y.size < g or not np.array_equal(y[y.size - g :], grid):
            raise InvalidInput("conditioning", f"the env's conditioning vector, ending with the problem's "
                               f"{g}-cell occupancy grid", f"{y.size} values that do not end with it")
    return np.concatenate([y[: y.size - g], box_set(problem, max_boxes).ravel()])


def condition_record(conditioning, problem, max_boxes: int) -> dict:
    """What a ``boxes`` model stores as ``metadata.condition``: how to build its condition from a problem."""
    y = np.asarray(conditioning).ravel()
    boxes = obstacle_boxes(problem)
    k = 0 if boxes is None else int(boxes[0].shape[1])
    return {"kind": "boxes", "max_boxes": positive_int(max_boxes, "max_boxes"), "box_dim": k,
            "vector_dim": int(y.size), "grid_size": grid_size(problem),
            "element": f"lo ({k}), hi ({k}), mask (1 = box, 0 = empty slot)"}


def read_condition(record, y_dim: int) -> dict | None:
    """Check a model's ``metadata.condition``: None (the env's vector) or a ``boxes`` record that fits ``y_dim``.

    Raises:
        InvalidInput: field ``metadata.condition``, a record of another kind or whose sizes do not add up.
    """
    if record is None:
        return None
    if not isinstance(record, dict) or record.get("kind") not in CONDITIONS:
        raise InvalidInput("metadata.condition", f"null or an object whose kind is one of {list(CONDITIONS)}",
                           str(record)[:80])
    if record["kind"] == "vector":
        return None
    try:
        k, b, v, g = (int(record[key]) for key in ("max_boxes", "box_dim", "vector_dim", "grid_size"))
    except (KeyError, TypeError, ValueError):
        raise InvalidInput("metadata.condition", "max_boxes, box_dim, vector_dim and grid_size integers",
                           str(record)[:80]) from None
    if min(k, b) < 1 or g < 0 or v - g + k * (2 * b + 1) != y_dim:
        raise InvalidInput("metadata.condition", f"sizes that give the model's {y_dim} conditions "
                           "(vector_dim - grid_size + max_boxes * (2 box_dim + 1))", str(record)[:80])
    return record


def model_condition(model, conditioning, problem) -> np.ndarray:
    """The condition ``model`` takes for ``problem``, from the env's conditioning vector.

    A model whose ``condition`` is None takes the vector as it is; a ``boxes`` model takes
    :func:`box_condition` with its slots.

    Raises:
        InvalidInput: the vector or the problem do not fit the model's condition (named in the message).
    """
    record = getattr(model, "condition", None)
    y = np.asarray(conditioning, dtype=np.float32)
    if record is None:
        return y
    if y.size != record["vector_dim"]:
        raise InvalidInput("conditioning", f"the env's conditioning vector of {record['vector_dim']} values (the "
                           f"model's 'boxes' condition replaces its {record['grid_size']}-cell grid with the "
                           "problem's boxes)", f"{y.size} values")
    boxes = obstacle_boxes(problem)
    k = 0 if boxes is None else int(boxes[0].shape[1])
    if boxes is not None and k != record["box_dim"]:
        raise InvalidInput("problem.boxes", f"boxes of {record['box_dim']} coordinates (the model's)", f"{k}")
    return box_condition(y, problem, record["max_boxes"])

"""The one planner registry: name -> class, used by everything that takes a planner by name.

A new planner is one module plus one line here.

Example:
    >>> from planners.registry import PLANNERS, planner_class
    >>> sorted(PLANNERS)
    ['bit', 'fmt', 'prm', 'rrt']
    >>> planner_class("fmt").__name__
    'FMTStar'
"""

from __future__ import annotations

from planners.bit_star import BITStar
from planners.errors import InvalidInput
from planners.fmt import FMTStar
from planners.prm import PRMStar
from planners.rrt_star import RRTStar

__all__ = ["PLANNERS", "planner_class"]

#: Every planner by its name (the ``name`` attribute of its class).
PLANNERS: dict[str, type] = {"fmt": FMTStar, "prm": PRMStar, "rrt": RRTStar, "bit": BITStar}


def planner_class(name: str) -> type:
    """The planner class registered as ``name``.

    Raises:
        InvalidInput: ``name`` is not a registered planner.

    Example:
        >>> from planners.core import box_world_problem
        >>> from planners.registry import planner_class
        >>> problem = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)
        >>> planner_class("prm")(problem, seed=0).solve(n_samples=200).success
        True
        >>> planner_class("astar")
        Traceback (most recent call last):
        ...
        planners.errors.InvalidInput: planner: expected one of ['bit', 'fmt', 'prm', 'rrt'], got 'astar'
    """
    try:
        return PLANNERS[name]
    except (KeyError, TypeError):
        raise InvalidInput("planner", f"one of {sorted(PLANNERS)}", name) from None

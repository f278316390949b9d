"""Numbers from JSON, strictly: numbers only (no strings, no booleans), finite, of a magnitude float64 can square.

Problem files are read through these: ``"0.1"`` or ``true`` is not a coordinate,
a 400-digit integer is not silently infinite, and coordinates stay within
:data:`MAX_MAGNITUDE` (beyond it squared distances overflow float64; nothing in a
planning problem needs more).

Example:
    >>> from lsd_envs.worlds.json_numbers import json_numbers
    >>> json_numbers([[0, 0.5], [1, 2]]).tolist()
    [[0.0, 0.5], [1.0, 2.0]]
    >>> json_numbers(["0.1", 0.2])
    Traceback (most recent call last):
    ...
    TypeError: '0.1' is not a JSON number
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["MAX_MAGNITUDE", "MIN_WIDTH", "is_json_number", "json_numbers"]

#: the largest coordinate, radius or tolerance a problem file may hold
MAX_MAGNITUDE = 1e6
#: the smallest extent of the bounds in any coordinate (below it squared distances underflow)
MIN_WIDTH = 1e-6


def is_json_number(value: Any) -> bool:
    """Whether ``value`` is a JSON number (an int or float, not a bool) that converts to a finite float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:  # an integer too large for a float
        return False


def json_numbers(value: Any) -> np.ndarray:
    """A nested list of JSON numbers as a float64 array.

    Raises:
        TypeError: a leaf is not a number (a string, a boolean, None, a dict, ...).
        ValueError: a number is not finite (or too large for a float), or the lists are ragged.
    """
    def check(v: Any) -> None:
        if isinstance(v, (list, tuple)):
            for item in v:
                check(item)
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            raise TypeError(f"{v!r} is not a JSON number")
        elif not is_json_number(v):
            raise ValueError(f"{str(v)[:40]} is not a finite number")

    check(value)
    return np.asarray(value, dtype=np.float64)

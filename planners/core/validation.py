"""Input checking shared by every module: state arrays, seeds, positive numbers.

Example:
    >>> import numpy as np
    >>> from planners.core.validation import as_states, as_generator
    >>> as_states([[0.1, 0.2]], dim=2, name="samples").shape
    (1, 2)
    >>> int(as_generator(3).integers(10)) == int(np.random.default_rng(3).integers(10))
    True
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planners.errors import InvalidInput

RngLike = np.random.Generator | int | None


def as_generator(rng: RngLike) -> np.random.Generator:
    """Turn ``rng`` (a Generator, a seed or None) into a ``numpy.random.Generator``."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or (isinstance(rng, (int, np.integer)) and not isinstance(rng, bool)):
        if rng is not None and rng < 0:
            raise InvalidInput("seed", "a non-negative integer", rng)
        return np.random.default_rng(rng)
    raise InvalidInput("rng", "a numpy Generator, an integer seed or None", rng)


def c_array(value: Any, dtype=np.float64) -> np.ndarray:
    """``value`` as a writable, C-contiguous array of ``dtype``, copied only when needed.

    The numba kernels are compiled (and warmed up) for exactly this array type;
    a read-only or strided array would make numba compile another specialisation.

    Example:
        >>> import numpy as np
        >>> from planners.core.validation import c_array
        >>> x = c_array(np.broadcast_to(np.zeros(2), (3, 2)))
        >>> x.flags.c_contiguous, x.flags.writeable
        (True, True)
    """
    arr = np.ascontiguousarray(value, dtype=dtype)
    return arr if arr.flags.writeable else arr.copy()


def as_states(value: Any, dim: int, name: str = "states") -> np.ndarray:
    """Validate a batch of states: a finite float array of shape (n, dim).

    Args:
        value: array-like of shape (n, dim).
        dim: the state dimension.
        name: the argument's name, for the error message.

    Returns:
        A float64 array of shape (n, dim) (a view when no conversion was needed).
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput(name, f"a numeric array of shape (n, {dim})", value) from None
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise InvalidInput(name, f"an array of shape (n, {dim})", f"shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInput(name, "finite values (no NaN or inf)", arr)
    return arr


def as_state(value: Any, dim: int, name: str = "state") -> np.ndarray:
    """Validate one state: a finite float vector of shape (dim,)."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput(name, f"a numeric vector of length {dim}", value) from None
    if arr.shape != (dim,):
        raise InvalidInput(name, f"a vector of shape ({dim},)", f"shape {arr.shape}: {value!r}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInput(name, "finite values (no NaN or inf)", arr)
    return arr


def positive(value: Any, name: str, allow_zero: bool = False) -> float:
    """Validate a positive finite number and return it as float."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(name, "a number", value) from None
    ok = np.isfinite(number) and (number >= 0 if allow_zero else number > 0)
    if not ok:
        raise InvalidInput(name, "a finite number >= 0" if allow_zero else "a finite number > 0", value)
    return number


def fraction(value: Any, name: str) -> float:
    """Validate a number in [0, 1] (not a bool) and return it as float.

    Example:
        >>> from planners.core.validation import fraction
        >>> fraction(0.6, "core_reach")
        0.6
    """
    if isinstance(value, (bool, np.bool_)):
        raise InvalidInput(name, "a number in [0, 1]", value)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(name, "a number in [0, 1]", value) from None
    if not 0.0 <= number <= 1.0:  # NaN fails too
        raise InvalidInput(name, "a number in [0, 1]", value)
    return number


def positive_int(value: Any, name: str, minimum: int = 1) -> int:
    """Validate an integer >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidInput(name, f"an integer >= {minimum}", value)
    if value < minimum:
        raise InvalidInput(name, f"an integer >= {minimum}", value)
    return int(value)

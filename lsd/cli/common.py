"""Parsing helpers shared by the subcommands."""

from __future__ import annotations

import json

from planners.errors import InvalidInput


def seed_arg(value: str, flag: str = "--seed") -> int:
    """A non-negative integer seed from a command-line string."""
    try:
        seed = int(value)
    except ValueError:
        raise InvalidInput(flag, "a non-negative integer", value) from None
    if seed < 0:
        raise InvalidInput(flag, "a non-negative integer", value)
    return seed


def int_list(text: str, flag: str) -> list[int]:
    """Comma-separated integers (``50,100,200``)."""
    try:
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InvalidInput(flag, "comma-separated integers, e.g. 50,100,200", text) from None


def float_list(text: str, flag: str) -> tuple[float, ...]:
    """Comma-separated numbers."""
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InvalidInput(flag, "comma-separated numbers", text) from None


def names_list(text: str, flag: str) -> list[str]:
    """Comma-separated names, blanks dropped."""
    return [v.strip() for v in text.split(",") if v.strip()]


def json_object(text: str, flag: str) -> dict:
    """A JSON object (``--env-kwargs``)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        raise InvalidInput(flag, "a JSON object", text) from None
    if not isinstance(value, dict):
        raise InvalidInput(flag, "a JSON object", text)
    return value

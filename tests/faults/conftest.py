"""Shared helpers of the fault suite: run ``lsd`` in-process and read its exit status and message."""

from __future__ import annotations

import json

import pytest

from lsd.cli import main

README_PROBLEM = {"dim": 2, "bounds": [[0, 0], [1, 1]], "boxes": [[[0.4, 0.4], [0.6, 0.6]]],
                  "start": [0.1, 0.1], "goal": [0.9, 0.9], "goal_radius": 0.05}


@pytest.fixture
def lsd(capsys):
    """``lsd(*args)`` -> (exit status, stderr); a traceback fails the test."""
    def run(*args):
        capsys.readouterr()
        status = main([str(a) for a in args])
        return status, capsys.readouterr().err
    return run


@pytest.fixture
def problem_file(tmp_path):
    """``problem_file(**changes)`` -> the README's example problem with ``changes``, as a file."""
    def make(text: str | None = None, **changes):
        path = tmp_path / f"p{len(list(tmp_path.glob('p*.json')))}.json"
        path.write_text(text if text is not None else json.dumps({**README_PROBLEM, **changes}))
        return path
    return make

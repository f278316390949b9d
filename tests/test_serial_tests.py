"""The ``serial`` rule of ``tests/conftest.py`` names real tests, and covers every test that reads the clock.

The suite runs in two phases (the README's test command): what is not ``serial`` under two xdist workers,
then the ``serial`` tests alone. A test whose assertion depends on the wall clock must be in the second
phase; these checks read the test sources (no collection, no subprocess) and fail naming the test to add.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from lsd_envs.conformance import world_checks
from planners.conformance import planner_checks
from planners.core import box_world_problem
from planners.prm import PRMStar
from tests.conftest import PARALLEL_DESPITE_THE_CLOCK, SERIAL_TESTS, is_serial

ROOT = Path(__file__).resolve().parent.parent

#: What marks a test as reading the clock or the load: a timer, a signal sent, a time limit given.
CLOCK = re.compile(r"\btime\.(perf_counter|monotonic|time)\(|\bos\.killpg?\(|\btime_limit=\d|--time-limit"
                   r"|\.solve\(\d*\.\d|\bwithin\([^)\n]*time_s|\bseconds\s*<|\btime_s\b[^\n]*<")


def functions_of_the_tests() -> dict[str, str]:
    """``path::name`` -> source of every ``test_*`` function of the test modules."""
    found = {}
    for path in sorted((ROOT / "tests").rglob("test_*.py")):
        if path == Path(__file__).resolve():
            continue  # this module's own examples of the patterns
        text = path.read_text()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef) and node.name.startswith("test_"):
                found[f"{path.relative_to(ROOT).as_posix()}::{node.name}"] = ast.get_source_segment(text, node)
    return found


def test_the_rule_matches_node_ids_with_and_without_parameters():
    assert is_serial("tests/planners/test_prm.py::test_time_limit_only")
    assert is_serial("tests/faults/test_signals.py::test_evaluate_stops_keeps_its_parts_and_resumes")
    assert is_serial("tests/faults/test_budgets.py::test_cli_time_limit[prm]")
    assert is_serial("tests/envs/test_world_checks.py::test_world_conformance[lsd/Chain8-v0-check_time_limit_honoured[bit]]")
    assert is_serial("tests/planners/test_conformance.py::test_planner_conformance[bit-one_box-time_limit-"
                     "check_time_budget_respected]")
    assert is_serial("tests/envs/test_spacecraft.py::test_planner_conformance_on_the_spacecraft["
                     "prm-check_time_budget_respected]")
    assert not is_serial("tests/planners/test_prm.py::test_time_limit_only_not")
    assert not is_serial("tests/envs/test_world_checks.py::test_world_conformance[lsd/Chain8-v0-check_seeds_in_range]")
    assert not is_serial("tests/planners/test_conformance.py::test_planner_conformance[bit-one_box-"
                         "check_result_invariants]")
    assert not is_serial("planners/prm.py::planners.prm")


def test_every_serial_pattern_names_a_test_that_exists():
    functions = functions_of_the_tests()
    for pattern in SERIAL_TESTS:
        path, _, name = pattern.partition("::")
        if "*" in path:
            continue  # a check matched by name in every module (test_the_parametrized_serial_checks_keep_their_names)
        assert (ROOT / path).is_file(), f"SERIAL_TESTS names {path}, which is gone"
        name = name.split("[")[0]
        if name != "*":
            assert f"{path}::{name}" in functions, f"SERIAL_TESTS names {path}::{name}, which is gone"
    for test in PARALLEL_DESPITE_THE_CLOCK:
        assert test in functions, f"PARALLEL_DESPITE_THE_CLOCK names {test}, which is gone"


def test_the_parametrized_serial_checks_keep_their_names():
    """The conformance checks matched by name inside a parameter id are still called so."""
    assert "check_time_limit_honoured[fmt]" in dict(world_checks("lsd/Geometric2D-v0"))
    problem = box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)
    assert "check_time_budget_respected" in dict(planner_checks(lambda p: PRMStar(p, seed=0), problem))


def test_every_test_that_reads_the_clock_is_serial_or_says_why_not():
    functions = functions_of_the_tests()
    unmarked = sorted(name for name, source in functions.items()
                      if CLOCK.search(source) and not is_serial(name) and name not in PARALLEL_DESPITE_THE_CLOCK)
    assert not unmarked, (f"tests that read the clock, send a signal or give a time limit: {unmarked}; add each to "
                          "SERIAL_TESTS in tests/conftest.py (its assertion depends on the load) or to "
                          "PARALLEL_DESPITE_THE_CLOCK with the reason it does not")
    overlap = sorted(name for name in PARALLEL_DESPITE_THE_CLOCK if is_serial(name))
    assert not overlap, f"both serial and parallel: {overlap}"


def test_the_scan_finds_what_it_looks_for():
    for source in ("t0 = time.perf_counter()", "os.killpg(pid, 2)", "solve(time_limit=0.2)", "setup.solve(0.2)",
                   '"--time-limit", 1', "assert within(result.time_s, 0.5)", "assert status == 2 and seconds < 30",
                   "assert r.time_s < 2.0"):
        assert CLOCK.search(source), source
    for source in ("timeout=120", "solve(n_samples=200)", "planner.solve(400)", "within(rows, 0.05)",
                   "result.time_s == 0.5", "time_limit=None"):
        assert not CLOCK.search(source), source


def test_the_readme_test_command_runs_both_phases_and_the_docs_quote_it():
    command = re.search(r"^python3\.11 -m venv \.venv-test .*$", (ROOT / "README.md").read_text(), re.MULTILINE)
    assert command and command.group(0).endswith(
        ' -m pytest -n 2 -m "not serial" && .venv-test/bin/python -m pytest -m serial'), command
    assert command.group(0) in (ROOT / "docs" / "getting-started.md").read_text().splitlines()
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    at = ci.index(command.group(0))  # under set +e, its status checked on the lines after it
    assert ci[at - 1] == "set +e" and ci[at + 1] == "status=$?" and ci[at + 2] == "set -e"

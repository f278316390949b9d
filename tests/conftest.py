"""Shared fixtures (small problems with known optima) and the rule that marks the ``serial`` tests.

The README's test command runs the suite in two phases: ``-n 2 -m "not serial"`` (two pytest-xdist workers),
then ``-m serial`` alone. A test is serial when what it asserts depends on the wall clock or on the machine's
load, which a second worker changes: a time limit kept to within tens of milliseconds, a job that must stop
within seconds of a signal (and a race between the signal and the job's progress), compile time against run
time, an OMPL solve given seconds rather than samples, an elapsed time bounded within about ten times its
honest value. Subprocess ``timeout=`` hang guards and bounds of seconds on millisecond refusals stay in the
parallel phase. ``tests/test_serial_tests.py`` fails on a test that reads the clock or sends a signal and is
in neither list below.
"""

import os
import re
import signal

import numpy as np
import pytest

from planners.core import box_world_problem

#: Node ids (relative to the repository root) of the serial tests; ``*`` matches anything, and a pattern
#: without ``[`` also matches the test's parametrized cases.
SERIAL_TESTS = (
    # signals: the job stops within seconds, and the signal must land between its first and last part
    "tests/faults/test_signals.py::*",
    "tests/lsd/test_jobs_interruption.py::test_a_real_signal_wrapped_on_its_way_out_stops_the_job_as_an_interruption",
    "tests/lsd/test_reference.py::test_ctrl_c_keeps_finished_problems_and_the_same_command_resumes_without_repeating_them",
    "tests/lsd/test_rl_checkpoint.py::test_signals_wait_for_a_commit_then_arrive",
    "tests/lsd/test_rl_checkpoint.py::test_ctrl_c_at_a_checkpoint_then_resume_keeps_every_validation_row",
    # time limits kept to 10 % + 50 ms, and work done within a time limit
    "tests/faults/test_budgets.py::*",
    # (the conformance suites' timed checks, in whichever module runs them: matched by their names)
    "tests/*::*-check_time_limit_honoured[*",
    "tests/*::*-check_time_budget_respected]",
    "tests/envs/test_bad_input_worlds.py::test_a_fine_chain_resolution_honours_the_time_limit",
    "tests/envs/test_bad_input_worlds.py::test_a_long_chain_edge_stops_at_the_deadline_and_pieces_give_the_same_answers",
    "tests/envs/test_bad_input_worlds.py::test_the_spacecraft_honours_the_time_limit",
    "tests/planners/test_rrt_star.py::test_wall_not_solved_quickly",
    "tests/planners/test_rrt_star.py::test_time_limit_respected",
    "tests/planners/test_rrt_star.py::test_large_tree_is_valid_and_path_passes_a_finer_independent_check",
    "tests/planners/test_bit_star.py::test_wall_not_solved_quickly",
    "tests/planners/test_bit_star.py::test_time_limit_respected",
    "tests/planners/test_prm.py::test_time_limit_only",
    "tests/planners/test_fmt.py::test_walled_off_goal_is_not_solved",
    "tests/planners/test_crowding.py::test_time_limit_stops_the_density_estimate_and_local_graph",
    "tests/faults/test_memory.py::test_every_planner_refuses_huge_n_before_allocating",
    "tests/faults/test_memory.py::test_cli_plan_refuses_1e8_samples_at_once",
    "tests/faults/test_memory.py::test_cli_3e6_samples_with_a_time_limit_is_refused_or_stopped",
    "tests/faults/test_memory.py::test_cli_evaluate_refuses_1e8_samples_before_writing",
    "tests/faults/test_memory.py::test_fine_resolution_is_checked_in_pieces_with_bounded_memory",
    "tests/faults/test_memory.py::test_model_config_with_huge_widths_is_refused_before_allocating",
    "tests/lsd/test_rl.py::test_tiny_train_then_evaluate_with_rl",
    # OMPL's planners are given seconds, not samples: what they find in 0.2 s depends on the load
    "tests/planners/test_ompl.py::*",
    # compilation against run time, on a cold numba cache
    "tests/planners/test_compile_time.py::*",
    "tests/lsd/test_evaluate.py::test_time_s_never_includes_compilation",
)

#: Tests that read the clock or send a signal but assert nothing a second worker changes, with the reason.
PARALLEL_DESPITE_THE_CLOCK = {
    "tests/planners/test_rrt_star.py::test_wall_with_time_limit_is_budget_exhausted":
        "the goal is walled off: every time limit ends budget-exhausted",
    "tests/planners/test_bit_star.py::test_wall_with_time_limit_is_budget_exhausted":
        "the goal is walled off: every time limit ends budget-exhausted",
    "tests/planners/test_edge_keys.py::test_a_time_limited_solve_finds_what_an_unlimited_one_finds":
        "a 60 s limit on a solve of well under a second",
    "tests/envs/test_bad_input_worlds.py::test_a_million_asteroids_are_refused_before_any_is_drawn":
        "10 s for a refusal of milliseconds",
    "tests/envs/test_bad_input_worlds.py::test_a_chain_resolution_outside_its_range_is_refused":
        "--time-limit is passed; the refusal comes before any planning",
    "tests/faults/test_resume.py::test_a_failed_argument_does_not_block_the_corrected_rerun":
        "--time-limit is passed; what is checked is the refusal and the rerun",
    "tests/benchmarks/test_ompl_peer.py::test_rejects_bad_arguments":
        "time_limit is refused, not used",
}


def _serial_pattern(pattern: str) -> re.Pattern:
    regex = ".*".join(map(re.escape, pattern.split("*")))
    return re.compile(regex if "[" in pattern else regex + r"(\[.*)?")


SERIAL_PATTERNS = tuple(_serial_pattern(p) for p in SERIAL_TESTS)


def is_serial(nodeid: str) -> bool:
    """Whether the test with this node id is in ``SERIAL_TESTS``.

    Example:
        >>> is_serial("tests/planners/test_prm.py::test_time_limit_only"), is_serial("tests/test_docs.py::test_x")
        (True, False)
    """
    return any(p.fullmatch(nodeid) for p in SERIAL_PATTERNS)


@pytest.hookimpl(tryfirst=True)  # before ``-m`` deselects by marker
def pytest_collection_modifyitems(config, items):
    """Mark the tests of ``SERIAL_TESTS`` ``serial``."""
    for item in items:
        if is_serial(item.nodeid):
            item.add_marker(pytest.mark.serial)


def pytest_configure(config):
    """A run started in the background of a shell (``cmd &``, nohup) or as a pytest-xdist worker ignores SIGINT,
    and the jobs the tests start would inherit that: restore Python's default, so the signal tests (Ctrl-C to
    a job) see what a user's terminal gives."""
    if os.environ.get("PYTEST_XDIST_WORKER") or signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture
def wall_problem():
    """2-D: a wall x in [0.4, 0.6], y in [0, 0.8]; the optimum goes over its top corners."""
    return box_world_problem(([0, 0], [1, 1]), [([0.4, 0.0], [0.6, 0.8])], [0.1, 0.1], [0.9, 0.1], 0.05)


@pytest.fixture
def wall_optimum():
    a = np.hypot(0.3, 0.7)
    return a + 0.2 + a - 0.05  # start -> (0.4,0.8) -> (0.6,0.8) -> goal ball boundary


@pytest.fixture
def empty_problem():
    return box_world_problem(([0, 0], [1, 1]), [], [0.1, 0.1], [0.9, 0.9], 0.05)


@pytest.fixture
def walled_off_problem():
    """The goal sits in a closed box of walls: no path exists."""
    walls = [([0.7, 0.7], [1.0, 0.72]), ([0.7, 0.7], [0.72, 1.0])]
    return box_world_problem(([0, 0], [1, 1]), walls, [0.1, 0.1], [0.9, 0.9], 0.05)

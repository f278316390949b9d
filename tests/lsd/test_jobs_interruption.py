"""An interruption that comes back wrapped by compiled code still stops a job as an interruption.

The signal handler raises :class:`~lsd.jobs.JobInterrupted` wherever the main thread is; inside a numba
dispatcher it returns as ``SystemError: ... returned a result with an exception set`` (seen on a real
SIGTERM to ``lsd reference``), which used to end the job with a traceback instead of its message.
"""

from __future__ import annotations

import os
import signal

import pytest

from lsd.jobs import JobInterrupted, JobRunner, interruption_behind


def _wrapped_by_compiled_code(task):
    try:
        raise JobInterrupted(signal.SIGTERM)
    except JobInterrupted as stop:
        raise SystemError("CPUDispatcher(<function pair_costs>) returned a result with an exception set") from stop


def _signal_then_wrap(task):
    """A real SIGTERM to this process, raised by the runner's handler here, then wrapped as compiled code does."""
    try:
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(10_000_000):   # the handler runs between bytecodes, well within this loop
            pass
    except JobInterrupted as stop:
        raise SystemError("returned a result with an exception set") from stop
    return task


def _fails(task):
    raise ValueError(f"task {task} failed")


def test_a_wrapped_interruption_is_raised_as_the_interruption():
    runner = JobRunner(workers=1, progress=False)
    with pytest.raises(JobInterrupted) as err:
        list(runner.map(_wrapped_by_compiled_code, [0, 1]))
    assert err.value.signum == signal.SIGTERM
    assert isinstance(err.value.__cause__, SystemError)


def test_a_real_signal_wrapped_on_its_way_out_stops_the_job_as_an_interruption():
    runner = JobRunner(workers=1, progress=False)
    with pytest.raises(JobInterrupted) as err:
        list(runner.map(_signal_then_wrap, [0]))
    assert err.value.signum == signal.SIGTERM


def test_other_errors_are_not_taken_for_interruptions():
    with pytest.raises(ValueError, match="task 0 failed"):
        list(JobRunner(workers=1, progress=False).map(_fails, [0]))
    assert interruption_behind(ValueError("x")) is None
    cycle = RuntimeError("a")
    cycle.__context__ = RuntimeError("b")
    cycle.__context__.__context__ = cycle
    assert interruption_behind(cycle) is None

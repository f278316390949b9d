"""One job runner for every pipeline: local worker processes or a Dask cluster, stopped cleanly by a signal.

``lsd generate``, ``lsd evaluate`` (and every pipeline after them) hand a list of
independent tasks to :class:`JobRunner`, which computes ``fn(task)`` for each and
yields the results **in task order**, with a bounded number of tasks in flight
(so memory does not grow with the job) and one progress bar on stderr. A
pipeline writes each finished part as it comes and skips finished parts when it
is run again: that is how every job resumes.

**Stopping.** While :meth:`JobRunner.map` runs, SIGINT (Ctrl-C; a terminal sends it
to the whole process group) and SIGTERM raise :class:`JobInterrupted` in the main
process. Worker processes ignore SIGINT, so only the main process decides: it stops
feeding tasks, terminates every worker (SIGTERM, then SIGKILL after two seconds),
and raises, leaving every part already written in place. Workers also exit by
themselves within a second when the main process dies without cleaning up
(SIGKILL): none is left behind holding a lock. A worker that dies while computing a
task (killed, out of memory) ends the job with :class:`WorkerFailed` naming the task.

Example:
    >>> from lsd.jobs import JobRunner
    >>> list(JobRunner(workers=1, progress=False).map(abs, [-2, 3, -1]))
    [2, 3, 1]
    >>> list(JobRunner(workers=2, progress=False).map(abs, range(-3, 3)))
    [3, 2, 1, 0, 1, 2]
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import sys
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing.connection import wait
from typing import Any

from planners.core.validation import positive_int
from planners.errors import InvalidInput, LsdError, MissingDependency

__all__ = ["JobInterrupted", "JobRunner", "WorkerFailed", "interruption_behind"]

#: seconds a terminated worker gets before it is killed
_TERMINATE_GRACE_S = 2.0
#: how often a worker checks that its parent is still alive
_ORPHAN_POLL_S = 0.25


class JobInterrupted(KeyboardInterrupt):
    """A job stopped by SIGINT or SIGTERM; every part finished before it is kept.

    Attributes:
        signum: the signal that stopped it.
        detail: what was kept and how to resume (set by the pipeline).
    """

    def __init__(self, signum: int, detail: str = ""):
        self.signum = int(signum)
        self.detail = detail
        super().__init__(self.message)

    @property
    def signal_name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        """The shell's convention: 128 + the signal number (130 for SIGINT, 143 for SIGTERM)."""
        return 128 + self.signum

    @property
    def message(self) -> str:
        return f"interrupted by {self.signal_name}" + (f": {self.detail}" if self.detail else "")

    def __reduce__(self):
        return (type(self), (self.signum, self.detail))


def interruption_behind(err: BaseException) -> JobInterrupted | None:
    """The :class:`JobInterrupted` an exception was raised from, if any (following ``__cause__`` and ``__context__``).

    The signal handler raises wherever the main thread is; inside compiled code (a numba dispatcher,
    a C extension calling back into Python) the interruption comes back wrapped, e.g. as a
    ``SystemError`` "returned a result with an exception set", and must still stop the job cleanly.

    Example:
        >>> import signal
        >>> try:
        ...     try:
        ...         raise JobInterrupted(signal.SIGTERM)
        ...     except JobInterrupted as stop:
        ...         raise SystemError("returned a result with an exception set") from stop
        ... except SystemError as err:
        ...     interruption_behind(err).signal_name
        'SIGTERM'
        >>> interruption_behind(ValueError("no")) is None
        True
    """
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, JobInterrupted):
            return err
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return None


class WorkerFailed(LsdError, RuntimeError):
    """A worker process died while computing a task."""


@contextmanager
def _signals_raise() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`JobInterrupted` (main thread only; elsewhere nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    stopping = []

    def handler(signum, frame):
        if not stopping:  # a second Ctrl-C while the workers are being stopped changes nothing
            stopping.append(signum)
            raise JobInterrupted(signum)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _exit_when_orphaned(parent: int) -> None:
    while True:
        time.sleep(_ORPHAN_POLL_S)
        if os.getppid() != parent:
            os._exit(1)


def _portable_error(err: BaseException) -> BaseException:
    """``err`` if it survives pickling (the parent re-raises it as is), else a RuntimeError with its traceback."""
    try:
        pickle.loads(pickle.dumps(err))  # a round trip of our own in-memory exception; no file is ever unpickled
        return err
    except Exception:  # noqa: BLE001 - whatever fails to pickle goes back as text
        text = "".join(traceback.format_exception(err)).rstrip()
        return RuntimeError(f"{type(err).__name__} in a worker: {err}\n{text}")


def _worker_main(conn, fn, initializer, initargs, parent: int) -> None:
    """A worker's loop: receive ``(index, task)``, send back ``(index, ok, result or error)``; ``None`` ends it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the main process alone decides what a Ctrl-C means
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a fork inherits the parent's raising handler
    threading.Thread(target=_exit_when_orphaned, args=(parent,), daemon=True).start()
    if initializer is not None:
        initializer(*initargs)
    while True:
        try:
            message = conn.recv()
        except EOFError:
            return
        if message is None:
            return
        index, task = message
        try:
            reply = (index, True, fn(task))
        except BaseException as err:  # noqa: BLE001 - every failure goes back to the parent
            reply = (index, False, _portable_error(err))
        conn.send(reply)


class _LocalPool:
    """Worker processes, each with its own pipe; at most ``prefetch`` tasks queued per worker."""

    def __init__(self, fn, workers: int, start_method: str, initializer, initargs, prefetch: int):
        ctx = multiprocessing.get_context(start_method)
        self.prefetch = prefetch
        self.procs, self.conns, self.queued = [], [], []
        for _ in range(workers):
            ours, theirs = ctx.Pipe()
            proc = ctx.Process(target=_worker_main, args=(theirs, fn, initializer, initargs, os.getpid()),
                               daemon=True, name="lsd-worker")
            proc.start()
            theirs.close()
            self.procs.append(proc)
            self.conns.append(ours)
            self.queued.append(deque())

    def map(self, tasks: Sequence, window: int) -> Iterator[Any]:
        n, sent, head = len(tasks), 0, 0
        done: dict[int, Any] = {}
        while head < n:
            for w, conn in enumerate(self.conns):
                while sent < n and len(self.queued[w]) < self.prefetch and sent - head < window:
                    try:
                        conn.send((sent, tasks[sent]))
                    except OSError:  # the worker is gone (its pipe closed): its sentinel reports it below
                        self.queued[w].append(sent)
                        sent += 1
                        break
                    self.queued[w].append(sent)
                    sent += 1
            by_conn = {c: w for w, c in enumerate(self.conns)}
            by_sentinel = {p.sentinel: w for w, p in enumerate(self.procs)}
            ready = wait(list(by_conn) + list(by_sentinel))
            for obj in sorted(ready, key=lambda o: o in by_sentinel):  # results before deaths
                if obj in by_conn:
                    w = by_conn[obj]
                    try:
                        index, ok, value = obj.recv()
                    except (EOFError, OSError):
                        continue  # its sentinel reports the death
                    self.queued[w].remove(index)
                    if not ok:
                        raise value
                    done[index] = value
                else:  # a worker ended before it was asked to: every death is a failure of the job
                    w = by_sentinel[obj]
                    proc = self.procs[w]
                    proc.join(0.1)
                    doing = (f"while computing task {self.queued[w][0]} ({_describe(tasks[self.queued[w][0]])})"
                             if self.queued[w] else "while idle")
                    raise WorkerFailed(f"a worker process (pid {proc.pid}) died with exit code {proc.exitcode} "
                                       f"{doing}; finished parts are kept, run the same command again to resume")
            while head in done:
                yield done.pop(head)
                head += 1

    def close(self, clean: bool) -> None:
        """Stop the workers: ask them to finish (``clean``) or terminate them; never leave one running."""
        if clean:
            for conn in self.conns:
                try:
                    conn.send(None)
                except OSError:
                    pass
            deadline = time.monotonic() + _TERMINATE_GRACE_S
            for proc in self.procs:
                proc.join(max(0.0, deadline - time.monotonic()))
        for proc in self.procs:
            if proc.is_alive():
                proc.terminate()
        deadline = time.monotonic() + _TERMINATE_GRACE_S
        for proc in self.procs:
            proc.join(max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                proc.kill()
                proc.join()
        for conn in self.conns:
            conn.close()


def _describe(task: Any) -> str:
    if isinstance(task, dict):
        keys = [k for k in ("seed", "index", "problem") if k in task]
        if keys:
            return ", ".join(f"{k} {task[k]}" for k in keys)
    return type(task).__name__


@dataclass
class JobRunner:
    """Runs ``fn(task)`` for many tasks; see the module docstring.

    Args:
        workers: local worker processes (1: in this process, no pool).
        scheduler: a Dask scheduler address or ``distributed.Client``; replaces ``workers``.
        progress: show a tqdm bar on stderr.
        desc: the bar's label.
        unit: what one task is, for the bar (``problem``).
        start_method: ``fork`` (default where available: fast, inherits imports) or
            ``spawn`` (for work that uses torch, which is not fork-safe).
        initializer: called once in every worker (and once in-process for ``workers=1``)
            with ``initargs``.
        initargs: its arguments.
        prefetch: tasks queued per worker beyond the one it computes.
    """

    workers: int = 1
    scheduler: Any = None
    progress: bool = True
    desc: str = ""
    unit: str = "problem"
    start_method: str | None = None
    initializer: Callable | None = None
    initargs: tuple = ()
    prefetch: int = 2

    def __post_init__(self) -> None:
        self.workers = positive_int(self.workers, "workers")
        self.prefetch = positive_int(self.prefetch, "prefetch")
        if self.scheduler is not None and self.workers != 1:
            raise InvalidInput("workers", "to be left out when a Dask scheduler is given", self.workers)
        methods = multiprocessing.get_all_start_methods()
        if self.start_method is None:
            self.start_method = "fork" if "fork" in methods else "spawn"
        if self.start_method not in methods:
            raise InvalidInput("start_method", f"one of {methods}", self.start_method)

    def map(self, fn: Callable[[Any], Any], tasks: Sequence, *, total: int | None = None, initial: int = 0,
            postfix: Callable[[Any], dict] | None = None) -> Iterator[Any]:
        """Yield ``fn(task)`` for each task, in order.

        Args:
            fn: a module-level function (it is sent to worker processes).
            tasks: the tasks (each picklable).
            total: the whole job's size, for the bar (default ``len(tasks)``).
            initial: parts already finished before this run (resumed), for the bar.
            postfix: maps a result to the bar's postfix fields.

        Raises:
            JobInterrupted: SIGINT or SIGTERM arrived; workers are gone when it is raised.
            WorkerFailed: a worker process died while computing a task.
        """
        tasks = list(tasks)
        from tqdm.auto import tqdm

        bar = tqdm(total=initial + len(tasks) if total is None else total, initial=initial, unit=self.unit,
                   desc=self.desc or None, disable=not self.progress or not tasks, file=sys.stderr, smoothing=0.05)
        try:
            with _signals_raise():
                try:
                    for result in self._results(fn, tasks):
                        bar.update(1)
                        if postfix is not None:
                            bar.set_postfix(postfix(result), refresh=False)
                        yield result
                except JobInterrupted:
                    raise
                except BaseException as err:
                    stop = interruption_behind(err)
                    if stop is None:
                        raise
                    raise stop from err
        finally:
            bar.close()

    def _results(self, fn, tasks: list) -> Iterator[Any]:
        if not tasks:
            return
        if self.scheduler is not None:
            yield from self._dask(fn, tasks)
            return
        if self.workers == 1 or len(tasks) == 1:
            if self.initializer is not None:
                self.initializer(*self.initargs)
            for task in tasks:
                yield fn(task)
            return
        pool = _LocalPool(fn, min(self.workers, len(tasks)), self.start_method, self.initializer, self.initargs,
                          self.prefetch)
        clean = False
        try:
            yield from pool.map(tasks, window=max(4 * self.workers, 8))
            clean = True
        finally:
            pool.close(clean)

    def _dask(self, fn, tasks: list) -> Iterator[Any]:
        try:
            from distributed import Client
        except ImportError:
            raise MissingDependency("dask", "dask", "Running on a Dask cluster (--scheduler)") from None
        own = not isinstance(self.scheduler, Client)
        client = Client(self.scheduler) if own else self.scheduler
        futures: deque = deque()
        try:
            if self.initializer is not None:
                client.run(self.initializer, *self.initargs)
            window = max(2 * (sum(client.nthreads().values()) or 1), 4)
            todo = iter(tasks)
            for task in todo:
                futures.append(client.submit(fn, task, pure=False))
                if len(futures) >= window:
                    break
            while futures:
                future = futures.popleft()
                result = future.result()
                future.release()
                for task in todo:
                    futures.append(client.submit(fn, task, pure=False))
                    break
                yield result
        finally:
            if futures:
                client.cancel(list(futures))
            if own:
                client.close()

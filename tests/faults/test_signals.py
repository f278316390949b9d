"""Real signals on real multi-worker runs: Ctrl-C and SIGTERM stop everything, keep finished parts, resume exactly.

Each test starts ``lsd generate --workers 2`` (or ``lsd evaluate --workers 2``) in a
process group of its own, waits for the first finished part, sends the signal
(to the whole group, as a terminal's Ctrl-C does, or to the main process
alone), and checks: exit within 5 s with 128 + the signal, a message saying what
was kept and how to resume, no process of the group left, the finished parts
still there, and that rerunning the same command finishes the job with the same
bytes as an uninterrupted run.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.skipif(os.name != "posix", reason="POSIX signals")]

GENERATE = ["generate", "--env", "lsd/Geometric2D-v0", "--problems", "100", "--samples", "4000", "--runs", "3",
            "--states-per-problem", "5", "--shard-size", "4", "--workers", "2", "--no-progress"]
EVALUATE = ["evaluate", "--env", "lsd/Geometric2D-v0", "--samplers", "uniform,hybrid", "--samples", "500,2000,4000",
            "--problems", "40", "--workers", "2", "--quiet"]


def lsd(args, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "lsd", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, **kwargs)


def wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting for {what}")
        time.sleep(0.05)


def group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def shards_done(out: Path) -> int:
    try:
        return json.loads((out / "manifest.json").read_text())["counts"]["shards_done"]
    except (OSError, ValueError, KeyError):
        return 0


def dataset_bytes(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.glob("shard-*.npz"))}


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("reference")
    proc = lsd(GENERATE + ["--out", str(out)])
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return out


def interrupt(args: list[str], out: Path, signum: int, whole_group: bool, started) -> subprocess.CompletedProcess:
    proc = lsd(args + ["--out", str(out)])
    try:
        wait_for(lambda: started(out) or proc.poll() is not None, 120, "the first finished part")
        assert proc.poll() is None, f"the job ended before it could be interrupted: {proc.communicate()}"
        sent = time.monotonic()
        if whole_group:
            os.killpg(proc.pid, signum)
        else:
            os.kill(proc.pid, signum)
        out_text, err_text = proc.communicate(timeout=10)
        stopped_in = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert stopped_in < 5.0, f"took {stopped_in:.1f} s to stop"
    wait_for(lambda: not group_alive(proc.pid), 2.0, "every worker to be gone")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out_text, err_text)


@pytest.mark.parametrize("signum, whole_group", [(signal.SIGINT, True), (signal.SIGINT, False),
                                                 (signal.SIGTERM, False)],
                         ids=["ctrl-c-to-the-group", "sigint-to-the-main-process", "sigterm-to-the-main-process"])
def test_generate_stops_keeps_its_shards_and_resumes_byte_identically(reference, tmp_path, signum, whole_group):
    out = tmp_path / "data"
    stopped = interrupt(GENERATE, out, signum, whole_group, lambda o: shards_done(o) >= 1)
    assert stopped.returncode == 128 + signum, stopped.stderr
    assert f"interrupted by {signal.Signals(signum).name}" in stopped.stderr
    assert "kept" in stopped.stderr and "run the same command again to resume" in stopped.stderr
    assert "Traceback" not in stopped.stderr
    kept = shards_done(out)
    assert 1 <= kept < 25
    finished = subprocess.run([sys.executable, "-m", "lsd", *GENERATE, "--out", str(out)], capture_output=True,
                              text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"]
    assert manifest["dataset_sha256"] == json.loads((reference / "manifest.json").read_text())["dataset_sha256"]
    assert dataset_bytes(out) == dataset_bytes(reference)


def test_killing_the_main_process_leaves_no_worker_holding_the_lock(reference, tmp_path):
    out = tmp_path / "data"
    interrupt(GENERATE, out, signal.SIGKILL, False, lambda o: shards_done(o) >= 1)
    finished = subprocess.run([sys.executable, "-m", "lsd", *GENERATE, "--out", str(out)], capture_output=True,
                              text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr
    assert dataset_bytes(out) == dataset_bytes(reference)


def test_evaluate_stops_keeps_its_parts_and_resumes(tmp_path):
    out = tmp_path / "eval"
    stopped = interrupt(EVALUATE, out, signal.SIGINT, True, lambda o: any((o / "parts").glob("*.csv")))
    assert stopped.returncode == 130, stopped.stderr
    assert "kept" in stopped.stderr and "run the same command again to resume" in stopped.stderr
    kept = {p.name: p.read_text() for p in (out / "parts").glob("*.csv")}
    assert 1 <= len(kept) < 40
    finished = subprocess.run([sys.executable, "-m", "lsd", *EVALUATE, "--out", str(out)], capture_output=True,
                              text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr
    parts = {p.name: p.read_text() for p in (out / "parts").glob("*.csv")}
    assert len(parts) == 40 and all(parts[name] == text for name, text in kept.items())  # finished parts untouched
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 40 * 2 * 3


def children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def test_a_killed_worker_ends_the_job_with_a_message_and_it_resumes(reference, tmp_path):
    out = tmp_path / "data"
    proc = lsd(GENERATE + ["--out", str(out)])
    try:
        wait_for(lambda: shards_done(out) >= 1 and len(children(proc.pid)) >= 2 or proc.poll() is not None, 120,
                 "the workers and a first shard")
        assert proc.poll() is None
        os.kill(children(proc.pid)[0], signal.SIGKILL)  # as the OOM killer would
        _, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 2, err
    assert "a worker process" in err and "died" in err and "run the same command again to resume" in err
    assert "Traceback" not in err
    wait_for(lambda: not group_alive(proc.pid), 2.0, "every worker to be gone")
    finished = subprocess.run([sys.executable, "-m", "lsd", *GENERATE, "--out", str(out)], capture_output=True,
                              text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr
    assert dataset_bytes(out) == dataset_bytes(reference)

"""The worker process, and how one job runs in one under a hard wall-time limit.

``python -m flexrr.experiment.worker`` reads jobs as JSON lines on stdin and
answers each with its row as one JSON line on stdout (anything a library
prints goes to stderr instead, so the protocol stays clean). It is a fresh
interpreter — started with ``subprocess``, not ``fork`` — because the
campaign's process has threads (progress, result collection) and an open
database, and a forked copy of either is a liability; a fresh interpreter
also gets ``PYTHONHASHSEED=0``, which makes the built-in planner's tie
breaking, and so a whole run, reproducible.

:class:`WorkerProcess` owns one such process in its own session (process
group): when a job overruns its limit the whole group — the worker and any
solver processes it forked (the ReCon portfolio) — gets SIGKILL, and the job
is recorded as ``timeout``. A worker also kills its group itself when the
campaign process disappears, so that a SIGKILLed campaign leaves nothing
running.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from dataclasses import replace
from typing import IO

from flexrr.experiment.cases import Job
from flexrr.experiment.row import ErrorStats, RowOutcome, RunRow

#: How long a worker may take to start and import flexrr before it says it is ready.
STARTUP_S = 60.0
READY = '{"ready": true}'


def execute(job: Job) -> RunRow:
    """Run ``job`` here; always returns a row (an exception becomes an ``error`` row)."""
    from flexrr.experiment.jobs import run_job

    t0 = time.perf_counter()
    try:
        row = run_job(job)
    except Exception as exc:
        trace = traceback.format_exc(limit=8)
        row = replace(job.row(RowOutcome.ERROR, f"{type(exc).__name__}: {exc}"), stats=ErrorStats(trace))
    return replace(row, wall_s=time.perf_counter() - t0)


def failed_row(job: Job, outcome: RowOutcome, reason: str, wall_s: float | None = None) -> RunRow:
    """The row of a job that returned nothing: killed at its limit (``timeout``) or a dead worker (``error``)."""
    return replace(job.row(outcome, reason), wall_s=wall_s)


def _watch_parent(parent: int) -> None:
    """Kill this worker's process group when the campaign process is gone (the worker was orphaned)."""
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            with contextlib.suppress(OSError):
                os.killpg(os.getpgrp(), signal.SIGKILL)
            os._exit(1)


def serve(lines: IO[str], out: IO[str]) -> None:
    """Answer each job line on ``lines`` with its row on ``out`` until end of input."""
    for line in lines:
        if not line.strip():
            continue
        job = Job.from_json(json.loads(line))
        out.write(json.dumps(execute(job).as_json(), sort_keys=True) + "\n")
        out.flush()


def main() -> int:
    parent = int(os.environ.get("FLEXRR_WORKER_PARENT", "0")) or os.getppid()
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    protocol = os.fdopen(os.dup(sys.stdout.fileno()), "w", encoding="utf-8")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # prints from libraries must not corrupt the protocol
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the campaign process decides when to stop
    import flexrr.experiment.jobs  # noqa: F401 - import before "ready", so a job's limit is its own time

    try:
        protocol.write(READY + "\n")
        protocol.flush()
        serve(sys.stdin, protocol)
    except BrokenPipeError:
        return 1
    return 0


def _descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (from /proc; empty where there is no /proc)."""
    children: dict[int, list[int]] = {}
    try:
        entries = os.listdir("/proc")
    except OSError:
        return []
    for entry in entries:
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    out: list[int] = []
    stack = [pid]
    while stack:
        for child in children.get(stack.pop(), ()):
            out.append(child)
            stack.append(child)
    return out


def kill_tree(pid: int) -> None:
    """SIGKILL the process group of ``pid`` and every process below it.

    Unified Planning starts ENHSP's JVM in a session of its own, out of
    reach of a group kill: the group is stopped first (it can start nothing
    new), then each descendant is killed by pid, then the group.
    """
    with contextlib.suppress(OSError):
        os.killpg(pid, signal.SIGSTOP)
    for p in _descendants(pid):
        with contextlib.suppress(OSError):
            os.kill(p, signal.SIGKILL)
    with contextlib.suppress(OSError):
        os.killpg(pid, signal.SIGKILL)


def worker_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONHASHSEED"] = env.get("FLEXRR_WORKER_HASHSEED", "0")
    env["FLEXRR_WORKER_PARENT"] = str(os.getpid())
    # the worker must import this flexrr even when it is not installed (a source checkout)
    src = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH", "")) if p)
    return env


class WorkerProcess:
    """One worker process, started on first use and restarted after a kill or a crash."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen[bytes] | None = None
        self.stderr: IO[bytes] | None = None
        self.buffer = b""

    @property
    def pid(self) -> int | None:
        return None if self.proc is None else self.proc.pid

    def start(self) -> str:
        """Start the worker and wait until it is ready; "" or why it could not start."""
        self.stderr = tempfile.TemporaryFile()  # noqa: SIM115 - kept open for the worker's life
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "flexrr.experiment.worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.stderr,
            env=worker_env(),
            start_new_session=True,
        )
        self.buffer = b""
        try:
            line = self._read_line(time.monotonic() + STARTUP_S)
        except EOFError:
            return self._death()
        if line is None or line.decode("utf-8", "replace").strip() != READY:
            self.kill()
            return "worker did not start" if line is None else f"worker said {line[:200]!r} at start"
        return ""

    def interrupt(self) -> None:
        """SIGKILL the worker's process group from another thread; the owning thread sees it die and cleans up."""
        proc = self.proc
        if proc is not None:
            with contextlib.suppress(OSError):
                os.killpg(proc.pid, signal.SIGKILL)

    def kill(self) -> None:
        """SIGKILL the worker's whole process tree and reap it (from the thread that owns the worker)."""
        proc = self.proc
        if proc is None:
            return
        kill_tree(proc.pid)
        with contextlib.suppress(OSError):
            proc.kill()
        with contextlib.suppress(Exception):
            proc.wait(timeout=10)
        for stream in (proc.stdin, proc.stdout):
            if stream is not None:
                with contextlib.suppress(OSError):
                    stream.close()
        if self.stderr is not None:
            self.stderr.close()
        self.proc = None
        self.stderr = None

    def _stderr_tail(self, size: int = 600) -> str:
        if self.stderr is None:
            return ""
        try:
            self.stderr.seek(0, os.SEEK_END)
            end = self.stderr.tell()
            self.stderr.seek(max(0, end - size))
            return self.stderr.read().decode("utf-8", "replace").strip()
        except OSError:
            return ""

    def _read_line(self, deadline: float) -> bytes | None:
        """The next protocol line, or ``None`` at the deadline; ``EOFError`` when the worker has died."""
        assert self.proc is not None and self.proc.stdout is not None
        fd = self.proc.stdout.fileno()
        while b"\n" not in self.buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            ready, _, _ = select.select([fd], [], [], min(remaining, 1.0))
            if not ready:
                continue
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                raise EOFError
            self.buffer += chunk
        line, self.buffer = self.buffer.split(b"\n", 1)
        return line

    def run(self, job: Job, stop: threading.Event | None = None) -> tuple[RunRow | None, str]:
        """Run ``job`` under its hard limit: (row, "") or (None, why the worker died).

        A job still running ``job.limit_s`` after it was sent (to a worker
        that said it is ready) is killed with its worker: the row is then a
        ``timeout``. ``stop`` set (Ctrl-C) kills the worker and returns
        (None, "stopped").
        """
        if self.proc is None or self.proc.poll() is not None:
            if self.proc is not None:
                self.kill()
            why = self.start()
            if why:
                return None, why
        assert self.proc is not None and self.proc.stdin is not None
        limit = job.limit_s
        t0 = time.monotonic()
        try:
            self.proc.stdin.write((json.dumps(job.as_json(), sort_keys=True) + "\n").encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            why = self._death()
            return None, why
        deadline = t0 + limit
        while True:
            if stop is not None and stop.is_set():
                self.kill()
                return None, "stopped"
            try:
                line = self._read_line(min(deadline, time.monotonic() + 0.5))
            except EOFError:
                return None, self._death()
            if line is not None:
                try:
                    return RunRow.from_json(json.loads(line)), ""
                except ValueError:
                    self.kill()
                    return None, f"worker answered something that is not a row: {line[:200]!r}"
            if time.monotonic() >= deadline:
                self.kill()
                return (
                    failed_row(
                        job, RowOutcome.TIMEOUT, f"killed at the hard limit of {job.limit_s:.0f} s", limit
                    ),
                    "",
                )

    def _death(self) -> str:
        assert self.proc is not None
        try:
            code = self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            code = None
        tail = self._stderr_tail()
        self.kill()
        if code is not None and code < 0:
            what = f"worker killed by signal {-code}"
        else:
            what = f"worker exited with status {code}"
        return what + (f": {tail.splitlines()[-1]}" if tail else "")

    def close(self) -> None:
        """End the worker: close its input (it exits when idle) and make sure it is gone."""
        proc = self.proc
        if proc is None:
            return
        if proc.stdin is not None:
            with contextlib.suppress(OSError):
                proc.stdin.close()
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=5)
        self.kill()


def run_isolated(job: Job) -> RunRow:
    """Run one job in a fresh worker process under its hard limit; always returns a row.

    This is the function a Dask worker runs: the job itself runs in a
    child process of the Dask worker, so that it can be killed at its limit.
    A worker that dies is retried once, as in the local runner.
    """
    for attempt in range(2):
        worker = WorkerProcess()
        try:
            row, why = worker.run(job)
        finally:
            worker.close()
        if row is not None:
            return row
        if attempt == 1:
            return failed_row(job, RowOutcome.ERROR, why)
    raise AssertionError("unreachable")


if __name__ == "__main__":
    raise SystemExit(main())

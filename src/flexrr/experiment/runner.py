"""Local worker processes: jobs run N at a time, each under a hard limit, rows handed back as they end.

Each of the ``workers`` slots is a thread that owns one
:class:`~flexrr.experiment.worker.WorkerProcess` and feeds it jobs from a
shared queue (the threads only wait on pipes; the work is in the
processes). A job that overruns its limit is killed with its worker, which
is replaced. A worker that dies under a job (a crash, the OOM killer, a
SIGKILL from outside) is replaced and the job is run once more; if it dies
again the job's row is an ``error``. Rows are yielded to the caller, which
alone writes the database.

Stopping (:meth:`LocalRunner.stop`, or Ctrl-C in the caller) kills every
worker; the jobs that were running have no row and run again next time.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Iterator, Sequence
from typing import Any

from flexrr.experiment.cases import Job
from flexrr.experiment.row import RowOutcome, RunRow
from flexrr.experiment.worker import WorkerProcess, failed_row

_DONE = object()


class LocalRunner:
    """Run jobs in ``workers`` local worker processes; :meth:`run` yields each job's row as it ends."""

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ValueError("--workers must be at least 1")
        self.workers = workers
        self.stopping = threading.Event()
        self.slots: list[WorkerProcess] = []
        self.lock = threading.Lock()

    def worker_pids(self) -> list[int]:
        """The pids of the worker processes now alive (for tests that kill one)."""
        with self.lock:
            return [w.pid for w in self.slots if w.pid is not None]

    def stop(self) -> None:
        self.stopping.set()
        with self.lock:
            slots = list(self.slots)
        for slot in slots:
            slot.interrupt()

    def _slot(self, todo: queue.Queue[Job], results: queue.Queue[Any]) -> None:
        worker = WorkerProcess()
        with self.lock:
            self.slots.append(worker)
        try:
            while not self.stopping.is_set():
                try:
                    job = todo.get_nowait()
                except queue.Empty:
                    break
                row = self._run(worker, job)
                if row is not None:
                    results.put(row)
        finally:
            worker.close()
            results.put(_DONE)

    def _run(self, worker: WorkerProcess, job: Job) -> RunRow | None:
        why = ""
        for _attempt in range(2):
            row, why = worker.run(job, self.stopping)
            if row is not None:
                return row
            if self.stopping.is_set():
                return None
        return failed_row(job, RowOutcome.ERROR, f"{why} (twice)")

    def run(self, jobs: Sequence[Job]) -> Iterator[RunRow]:
        """Yield the row of every job as it ends (in completion order); stop early with :meth:`stop`."""
        if not jobs:
            return
        todo: queue.Queue[Job] = queue.Queue()
        for job in jobs:
            todo.put(job)
        results: queue.Queue[Any] = queue.Queue()
        self.stopping.clear()
        threads = [
            threading.Thread(target=self._slot, args=(todo, results), daemon=True)
            for _ in range(min(self.workers, len(jobs)))
        ]
        for t in threads:
            t.start()
        running = len(threads)
        try:
            while running:
                try:
                    item = results.get(timeout=0.5)  # a timeout keeps Ctrl-C responsive
                except queue.Empty:
                    continue
                if item is _DONE:
                    running -= 1
                    continue
                yield item
        finally:
            if running:
                self.stop()
            for t in threads:
                t.join(timeout=15)

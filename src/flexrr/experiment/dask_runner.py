"""The same jobs on an existing Dask ``distributed`` cluster (``--dask ADDRESS``).

Each job is submitted as :func:`flexrr.experiment.worker.run_isolated`, which
runs it in a child process of the Dask worker under the job's hard limit
(a Dask task cannot be killed, a process can), and returns its row (job and
row cross to and from the cluster pickled, as the typed records they are); the
campaign process collects the rows as they complete and alone writes the
database. At most ``2 × the cluster's threads`` jobs are in flight, so that
an interrupted campaign has not queued the whole suite. The workers need
flexrr importable (the same environment as the campaign).
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator, Sequence
from typing import Any

from flexrr.errors import UsageError
from flexrr.experiment.cases import Job
from flexrr.experiment.row import RunRow


class DaskRunner:
    """Run jobs on the Dask scheduler at ``address``; :meth:`run` yields each job's row as it ends."""

    def __init__(self, address: str) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise UsageError("--dask needs dask.distributed: pip install 'flexrr[dask]'") from None
        try:
            self.client: Any = Client(address, timeout="20s")  # type: ignore[no-untyped-call]
        except (OSError, TimeoutError) as exc:
            raise UsageError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
        self.address = address
        self.futures: list[Any] = []

    def close(self) -> None:
        self.client.close()

    def threads(self) -> int:
        return max(1, int(sum(self.client.nthreads().values())))

    def stop(self) -> None:
        for future in self.futures:
            future.cancel()

    def run(self, jobs: Sequence[Job]) -> Iterator[RunRow]:
        from distributed import as_completed

        from flexrr.experiment.worker import run_isolated

        pending = list(jobs)
        in_flight = 2 * self.threads()
        completed: Any = as_completed()  # type: ignore[no-untyped-call]

        def submit() -> None:
            job = pending.pop(0)
            future = self.client.submit(
                run_isolated, job, pure=False, key=f"flexrr-{_key(job)}-{uuid.uuid4().hex[:8]}"
            )
            self.futures.append(future)
            completed.add(future)

        for _ in range(min(in_flight, len(pending))):
            submit()
        try:
            for future in completed:
                row: RunRow = future.result()
                self.futures.remove(future)
                if pending:
                    submit()
                yield row
        finally:
            self.stop()


def _key(job: Job) -> str:
    return f"{job.campaign}-{int(job.smoke)}-{job.case_id}-{job.config}".replace("/", "_")

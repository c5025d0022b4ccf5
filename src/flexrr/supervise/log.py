"""The event log of a run: JSON lines, one event per supervision step, a summary at the end.

The first line (``start``) records the configuration, the original plan and
the static facts once; each ``step`` line the observed dynamic state, the
prediction, any repair (its answer, wall and CPU time, new plan and its
stability), and the step executed; the last line is the ``summary``. Timing
fields end in ``_s``: remove them and two runs with the same seed give the
same log.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from flexrr.supervise.records import StepRecord


class EventLog:
    """Collects events; writes them as JSON lines when given a path."""

    def __init__(
        self, path: str | Path | None = None, listener: Callable[[dict[str, Any]], None] | None = None
    ) -> None:
        self.listener = listener
        self.events: list[dict[str, Any]] = []
        self._fh: IO[str] | None = open(path, "w", encoding="utf-8") if path is not None else None  # noqa: SIM115

    def write(self, event: StepRecord | dict[str, Any]) -> None:
        """Log ``event``: a step record (made JSON here) or a JSON event (``start``, ``summary``, ActS's)."""
        event = event_json(event)
        self.events.append(event)
        if self.listener is not None:
            self.listener(event)
        if self._fh is not None:
            self._fh.write(json.dumps(event, sort_keys=True) + "\n")
            self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def event_json(event: StepRecord | dict[str, Any]) -> dict[str, Any]:
    """The JSON of an event: a step record's :meth:`~StepRecord.as_json`, a JSON event as it is."""
    return event.as_json() if isinstance(event, StepRecord) else event


def without_timings(event: Any) -> Any:
    """The event with every ``*_s`` timing field removed (for determinism checks)."""
    if isinstance(event, dict):
        return {k: without_timings(v) for k, v in event.items() if not k.endswith("_s")}
    if isinstance(event, list):
        return [without_timings(v) for v in event]
    return event

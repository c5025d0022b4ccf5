"""The run report: an event log (``supervise.log``) into one self-contained HTML page.

``write_report(events_or_path, out)`` writes it; :func:`flexrr.report.page.run_report`
returns the text. The page is built from the log alone, so a log from a real robot
(the replay environment) gets the same report as a simulated run.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from flexrr.errors import UsageError
from flexrr.report.page import run_report
from flexrr.report.runlog import read_events

__all__ = ["read_events", "run_report", "write_report"]


def write_report(events: Sequence[Mapping[str, Any]] | str | Path, out: str | Path) -> Path:
    """Write the report of ``events`` (or of the log at that path) to ``out``; returns ``out``."""
    docs = read_events(events) if isinstance(events, str | Path) else events
    path = Path(out)
    try:
        path.write_text(run_report(docs), encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot write {path}: {exc.strerror}") from None
    return path

"""An event log that also writes every plan in the IPC/VAL form (``plan_ipc`` beside each ``plan``).

The supervisor records plans in flexrr's form, ``(fly f1 a2 a3) @zoom``;
VAL and Unified Planning read ``(fly_zoom f1 a2 a3)``, the flattened names
``flexrr flatten`` gives. ``flexrr run --log F --ipc`` uses this log.
"""

from __future__ import annotations

from typing import Any

from flexrr.lang.planfile import parse_plan_text
from flexrr.supervise.log import EventLog, event_json
from flexrr.supervise.records import StepRecord
from flexrr.task.plan import bind_plan, ipc_plan_text
from flexrr.task.task import Task


def ipc_of(task: Task, text: str) -> str:
    """A plan written by :func:`~flexrr.task.plan.plan_text`, in the IPC/VAL form."""
    return ipc_plan_text(bind_plan(task, parse_plan_text(text)))


def with_ipc(task: Task, event: Any) -> Any:
    """``event`` with ``plan_ipc`` beside every ``plan`` string, at any depth."""
    if isinstance(event, dict):
        out = {k: with_ipc(task, v) for k, v in event.items()}
        if isinstance(event.get("plan"), str):
            out["plan_ipc"] = ipc_of(task, event["plan"])
        return out
    if isinstance(event, list):
        return [with_ipc(task, v) for v in event]
    return event


class IpcEventLog(EventLog):
    """:class:`EventLog` whose events carry the IPC/VAL form of their plans too."""

    def __init__(self, task: Task, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.task = task

    def write(self, event: StepRecord | dict[str, Any]) -> None:
        super().write(with_ipc(self.task, event_json(event)))

"""``flexrr report``: the HTML report of a run from its event log (``flexrr run --log``, or a robot's replay).

Exit 0 when the page was written, 2 when the log cannot be read or is not
an event log (``file:line:column: message``), or the page cannot be written.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from flexrr.errors import InputError
from flexrr.report import read_events, write_report
from flexrr.report.runlog import LogError, line_of


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "report",
        help="the HTML report of a run from its event log",
        description="Read a JSON-lines event log (written by 'flexrr run --log', 'flexrr demo', or a replayed "
        "robot) and write one self-contained HTML page: the run in plain words, one plot per bounded "
        "resource against its bound with the impasses and repairs marked, the plan's versions and the "
        "step table. Exit 0 when written, 2 on a bad log or an unwritable output.",
    )
    p.add_argument("log", help="event log (JSON lines)")
    p.add_argument("-o", "--output", default="report.html", help="the HTML file (default report.html)")
    p.add_argument("--json", action="store_true", help="print {'report': path, 'events': n} as JSON")
    p.set_defaults(func=cmd_report)


def cmd_report(args: argparse.Namespace) -> int:
    events = read_events(args.log)
    try:
        path = write_report(events, args.output)
    except LogError as exc:
        raise InputError(args.log, line_of(args.log, exc.index), 1, str(exc)) from None
    if args.json:
        sys.stdout.write(json.dumps({"report": str(path), "events": len(events)}) + "\n")
    else:
        sys.stdout.write(f"report: {path}\n")
    return 0

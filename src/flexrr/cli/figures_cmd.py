"""``flexrr figures``: the PNG figures of Ch. 7 and §8.5, Table 7.1 and ``index.html``, from a results database.

Exit 0 when the files were written (a campaign missing from the database
only skips its figures), 2 when the database does not exist or is not a
flexrr results database, or the output folder cannot be written.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rich.console import Console

from flexrr.cli.common import need

EXIT_OK = 0


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "figures",
        help="draw the figures of Ch. 7, §8.5 and Ch. 9 and an HTML report from a results database",
        description="Read the results database written by 'flexrr bench' and write one PNG per figure of the "
        "thesis' Ch. 7 (Figs. 7.2-7.11) and §8.5 (Figs. 8.1-8.4), Table 7.1 as PNG and HTML, and index.html, "
        "each with the values the thesis states beside ours. A campaign missing from the database skips its "
        "figures (noted in index.html). Of a campaign's full and smoke runs the full one is used, unless "
        "--smoke. Exit 0 on success, 2 when the database is missing or not a flexrr results database.",
    )
    p.add_argument("--db", default="results.sqlite", help="results database (default results.sqlite)")
    p.add_argument("-o", "--output", default="figures", metavar="DIR", help="output folder (default figures)")
    p.add_argument("--smoke", action="store_true", help="draw the --smoke runs even where a full run exists")
    p.add_argument("--json", action="store_true", help="print the files written and skipped as JSON")
    p.set_defaults(func=cmd_figures)


def cmd_figures(args: argparse.Namespace) -> int:
    need("figures", "matplotlib")
    from flexrr.figures.render import render  # matplotlib takes a second to import: only for this command

    result = render(args.db, args.output, smoke=args.smoke)
    if args.json:
        doc = {
            "db": args.db,
            "files": [str(p) for p in result.files],
            "skipped": [{"figure": f, "reason": r} for f, r in result.skipped],
            "campaigns": {c: ("smoke" if s else "full") for c, s in result.campaigns.items()},
        }
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
        return EXIT_OK
    console = Console(highlight=False, soft_wrap=True)
    for path in result.files:
        console.print(str(path))
    for figure, reason in result.skipped:
        console.print(f"[yellow]skipped[/] {figure}: {reason}", style=None)
    return EXIT_OK

"""``flexrr flatten``, ``compact`` and ``domains``: MMA-PDDL ↔ PDDL 2.1, and the shipped files."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rich.table import Table

from flexrr import domains
from flexrr.cli.common import EXIT_OK, out, write
from flexrr.errors import UsageError
from flexrr.lang.flatten import compact, flatten
from flexrr.lang.load import load_domain
from flexrr.lang.write import write_mma_domain, write_pddl_domain


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "flatten",
        help="write an MMA domain as plain PDDL 2.1 (one action per modality)",
        description="Flatten (Fig. 3.2): each modality becomes an action named ACTION_MODALITY.",
    )
    p.add_argument("domain", help="domain file or shipped domain name")
    p.add_argument("-o", "--output", help="output file (default: standard output)")
    p.add_argument(
        "--map", metavar="FILE", help="also write the flattened-name → (action, modality) map as JSON"
    )
    p.set_defaults(func=cmd_flatten)

    p = sub.add_parser(
        "compact",
        help="group plain actions into multi-modality actions",
        description="Compact (Fig. 3.2): actions with the same parameters and the same "
        "propositional preconditions and effects become one MMA.",
    )
    p.add_argument("domain", help="plain PDDL 2.1 domain file")
    p.add_argument("-o", "--output", help="output file (default: standard output)")
    p.set_defaults(func=cmd_compact)

    p = sub.add_parser("domains", help="list the shipped domains, problems, plans and states")
    p.add_argument("--json", action="store_true", help="print paths as JSON")
    p.set_defaults(func=cmd_domains)


def cmd_flatten(args: argparse.Namespace) -> int:
    domain = load_domain(domains.resolve_domain(args.domain))
    try:
        flat, fmap = flatten(domain)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    write(write_pddl_domain(flat), args.output)
    if args.map:
        write(json.dumps(fmap.as_dict(), indent=2) + "\n", args.map)
    return EXIT_OK


def cmd_compact(args: argparse.Namespace) -> int:
    domain = load_domain(domains.resolve_domain(args.domain))
    try:
        mma = compact(domain)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    write(write_mma_domain(mma), args.output)
    return EXIT_OK


def cmd_domains(args: argparse.Namespace) -> int:
    if args.json:
        doc = {
            name: {
                "domain": str(domains.root() / name / "domain.pddl"),
                "files": [str(p) for p in domains.files(name)],
            }
            for name in domains.shipped()
        }
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
        return EXIT_OK
    table = Table(
        title="Shipped domains (use the name as DOMAIN, the file stem as PROBLEM/PLAN/STATE)",
        title_justify="left",
    )
    table.add_column("domain")
    table.add_column("problems")
    table.add_column("plans")
    table.add_column("states")
    table.add_column("events")
    for name in domains.shipped():
        fs = domains.files(name)
        events = [p for p in fs if p.name.endswith(".events.json")]
        states = [p for p in fs if p.suffix == ".json" and p not in events]
        table.add_row(
            name,
            " ".join(p.stem for p in fs if p.suffix == ".pddl"),
            " ".join(p.stem for p in fs if p.suffix == ".plan"),
            " ".join(p.stem for p in states),
            " ".join(p.name.removesuffix(".events.json") for p in events),
        )
    out().print(table)
    out().print(f"folder: {domains.root()}")
    return EXIT_OK

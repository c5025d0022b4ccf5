"""``flexrr generate``: a seeded problem and its plan from the App. B generators.

``flexrr generate rover --size 12 --seed 3 -o out/`` writes
``out/rover-n12-s3.pddl`` and ``out/rover-n12-s3.plan`` (for the shipped
domain ``rover``); the same arguments always write the same text. With
``--witness`` it also writes the witness plan (the same steps with
modalities that meet every goal from the initial state), when the generator
knows one. Exit 0 on success, 2 on bad usage.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from flexrr.cli import args as cli_args
from flexrr.errors import UsageError
from flexrr.generate import GENERATORS, generate, write


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "generate",
        help="write a seeded problem and its plan for a shipped domain (App. B generators)",
        description="Generate a problem of the shipped DOMAIN and a plan for it (thesis App. B). The numeric "
        "goals are set from the plan's predicted consumption so that the plan is, in most cases, partially "
        "valid at step 0 (a DMAP that a modality reassignment solves). The same arguments give the same text.",
    )
    p.add_argument("domain", choices=sorted(GENERATORS), help="shipped domain to generate for")
    p.add_argument(
        "--size",
        type=int,
        required=True,
        help="sites (rover), locations (driverlog), passengers (zenotravel)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--hard", action="store_true", help="add or tighten numeric goals (§7.2 hard cases)")
    p.add_argument(
        "--tightness",
        type=cli_args.number(low=-10, high=10),
        help="strictness of every numeric goal in [-10, 10] instead of a random draw (<= 0: the plan is valid)",
    )
    p.add_argument("-o", "--out", default=".", help="folder to write into (default: the current one)")
    p.add_argument("--witness", action="store_true", help="also write NAME.witness.plan when known")
    p.add_argument("--json", action="store_true", help="print the written paths as one JSON object")
    p.set_defaults(func=cmd_generate)


def cmd_generate(args: argparse.Namespace) -> int:
    if args.size < 1:
        raise UsageError(f"--size must be at least 1 (got {args.size})")
    if args.seed < 0:
        raise UsageError(f"--seed must not be negative (got {args.seed})")
    case = generate(args.domain, args.size, args.seed, hard=args.hard, tightness=args.tightness)
    witness_path: Path | None = None
    try:
        problem_path, plan_path = write(case, args.out)
        if args.witness and case.witness_text is not None:
            witness_path = Path(args.out) / f"{case.name}.witness.plan"
            witness_path.write_text(case.witness_text, encoding="utf-8")
    except OSError as error:
        raise UsageError(f"cannot write into '{args.out}': {error.strerror or error}") from None
    if args.json:
        doc = {
            "name": case.name,
            "domain": case.domain,
            "problem": str(problem_path),
            "plan": str(plan_path),
            "witness": str(witness_path) if witness_path else None,
            "plan_length": case.plan_length,
        }
        print(json.dumps(doc))
    else:
        print(f"{problem_path}\n{plan_path}" + (f"\n{witness_path}" if witness_path else ""))
        if args.witness and witness_path is None:
            print(f"{case.name}: the generator knows no witness for this case")
        print(
            f"{case.name}: {case.plan_length} step(s); {_status_note(case.domain, problem_path, plan_path)}"
        )
    return 0


def _status_note(domain: str, problem: Path, plan: Path) -> str:
    """What ``flexrr validate`` will answer for the generated plan, and why, with the commands to run."""
    from flexrr.loading import load
    from flexrr.simulate.predict import Status, predict

    loaded = load(domain, problem, plan)
    assert loaded.plan is not None
    status = predict(loaded.task, loaded.plan, loaded.state).status
    validate = f"flexrr validate {domain} {problem} {plan}"
    if status is Status.VALID:
        return f"the plan is valid ({validate} exits 0)"
    if status is Status.PARTIALLY_VALID:
        return (
            f"by design the plan is partially valid — its numeric goals are set past what it reaches, so "
            f"{validate} exits 1 and shows the shortfall; ReCon repairs it: "
            f"flexrr reconfigure {domain} {problem} {plan}"
        )
    return f"the plan is {status.value} ({validate} exits 1)"

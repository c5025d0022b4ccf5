"""The ``flexrr`` command line: one sub-command per job, errors as ``file:line:column``.

Exit status: 0 success (for ``validate``: the plan is valid), 1 a negative
answer (the plan is not valid), 2 bad input or usage.

The commands live in their own modules (``flexrr/cli/<name>_cmd.py``), listed in
:data:`COMMANDS` with their one-line help: only the chosen command's module is
imported, so ``flexrr --version`` and ``flexrr validate`` start fast.
"""

from __future__ import annotations

import sys
from importlib import import_module

from flexrr import __version__

TYPE_CHECKING = False  # as in flexrr/__init__.py: typing is not imported for ``flexrr --version``

if TYPE_CHECKING:
    import argparse
    from collections.abc import Sequence

    from flexrr.cli import args as cli_args

__all__ = ["COMMANDS", "build_parser", "main"]

EXIT_INPUT = 2


class Command:
    """A command's module (``flexrr.cli.<module>``, whose ``add_parser(sub)`` or ``add_parsers`` defines it)
    and its one line of ``flexrr --help`` (a test checks it equals the module's own)."""

    __slots__ = ("help", "module")

    def __init__(self, module: str, help: str) -> None:
        self.module = module
        self.help = help


#: Every command, in the order of ``flexrr --help``.
COMMANDS: dict[str, Command] = {
    "validate": Command("validate_cmd", "predict and classify a plan (valid / partially valid / invalid)"),
    "flatten": Command("domain_cmd", "write an MMA domain as plain PDDL 2.1 (one action per modality)"),
    "compact": Command("domain_cmd", "group plain actions into multi-modality actions"),
    "domains": Command("domain_cmd", "list the shipped domains, problems, plans and states"),
    "reconfigure": Command("recon_cmd", "find new modalities for the rest of a partially valid plan (ReCon)"),
    "plan": Command(
        "plan_cmd", "find a plan with modalities (the MMPP) from the initial or an observed state"
    ),
    "run": Command("run_cmd", "execute a plan under supervision in the noisy simulator (FLEX-RR)"),
    "demo": Command(
        "run_cmd", "the Planetary Rover mission of §6.7.1, repaired by a reconfiguration and a replan"
    ),
    "stability": Command("run_cmd", "distance and stability between two plans (§4.5.1)"),
    "kernel": Command(
        "kernel_cmd", "print the kernels of a plan, or check an observed state against one (Ch. 8)"
    ),
    "bench": Command(
        "bench_cmd", "run the thesis' experiments (§7.2-7.4, §8.5) as resumable campaigns into SQLite"
    ),
    "figures": Command(
        "figures_cmd", "draw the figures of Ch. 7, §8.5 and Ch. 9 and an HTML report from a results database"
    ),
    "generate": Command(
        "generate_cmd", "write a seeded problem and its plan for a shipped domain (App. B generators)"
    ),
    "terrain": Command("terrain_cmd", "make a synthetic terrain with missions for ActS (§9.6)"),
    "acts": Command(
        "acts_cmd", "one mission on a terrain with its drives supervised by ActS (Ch. 9), narrated"
    ),
    "report": Command("report_cmd", "the HTML report of a run from its event log"),
}

#: build_parser(ALL): every command fully defined (for tests and documentation).
ALL = "*"


def _chosen(argv: Sequence[str]) -> str | None:
    """The command named in ``argv``: its first word that is not an option (the top level takes no values)."""
    return next((word for word in argv if not word.startswith("-")), None)


def _define(sub: argparse._SubParsersAction[cli_args.Parser], module: str) -> None:
    mod = import_module(f"flexrr.cli.{module}")
    adder = getattr(mod, "add_parsers", None) or mod.add_parser
    adder(sub)


def build_parser(command: str | None = ALL) -> cli_args.Parser:
    """The ``flexrr`` parser; only ``command`` (every one for :data:`ALL`) is defined in full.

    The others are placeholders with their one-line help, so that ``flexrr --help`` lists them
    without importing their modules.
    """
    from flexrr.cli import args as cli_args

    parser = cli_args.Parser(
        prog="flexrr",
        description="Robust execution of plans that consume continuous resources (MMA-PDDL).",
        epilog="Exit status: 0 success, 1 negative answer (e.g. plan not valid), 2 bad input or usage.",
    )
    parser.add_argument("--version", action="version", version=f"flexrr {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    wanted = {c.module for n, c in COMMANDS.items() if command == ALL or n == command}
    for name, entry in COMMANDS.items():
        if name in sub.choices:
            continue
        if entry.module in wanted:
            _define(sub, entry.module)
        else:
            sub.add_parser(name, help=entry.help, add_help=False)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv == ["--version"]:  # answered before argparse and the commands are imported
        print(f"flexrr {__version__}")
        return 0
    from flexrr.cli import args as cli_args
    from flexrr.errors import FlexrrError, InputError

    parser = build_parser(_chosen(argv))
    try:
        args = cli_args.parse(parser, argv)
    except SystemExit as exc:  # usage errors (2), --help and --version (0): a status, not an exception
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    as_json = bool(getattr(args, "json", False))
    try:
        code: int = args.func(args)
        return code
    except InputError as exc:  # one line, whatever the message echoes from the file
        message = _printable(str(exc))
        print(message, file=sys.stderr)
        if as_json:
            cli_args.json_error(_printable(exc.message), exc.path, exc.line, exc.column)
        return EXIT_INPUT
    except FlexrrError as exc:
        print(f"flexrr: error: {_printable(str(exc))}", file=sys.stderr)
        if as_json:
            cli_args.json_error(_printable(str(exc)))
        return EXIT_INPUT
    except RecursionError:
        print("flexrr: error: input nested too deeply", file=sys.stderr)
        if as_json:
            cli_args.json_error("input nested too deeply")
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("flexrr: interrupted", file=sys.stderr)
        return 130


def _printable(text: str) -> str:
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


if __name__ == "__main__":
    raise SystemExit(main())

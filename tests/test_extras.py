"""A command that needs a missing extra says which ``pip install`` adds it, in one line, exit 2."""

from __future__ import annotations

import subprocess
import sys

import pytest

CASES = [
    (
        "z3",
        "smt",
        [
            "reconfigure",
            "zenotravel",
            "fig6-7",
            "fig6-7",
            "--state",
            "fig6-8",
            "--step",
            "3",
            "--backend",
            "smt",
        ],
    ),
    ("matplotlib", "figures", ["figures", "--db", "none.sqlite"]),
    ("scipy", "acts", ["terrain", "generate", "-o", "t"]),
]


@pytest.mark.parametrize(("module", "extra", "argv"), CASES)
def test_missing_extra_is_one_line_exit_2(module: str, extra: str, argv: list[str], tmp_path: object) -> None:
    code = (
        f"import sys; sys.modules[{module!r}] = None\n"
        "from flexrr.cli.main import main\n"
        f"raise SystemExit(main({argv!r}))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=str(tmp_path))
    assert done.returncode == 2, done.stderr
    assert (
        done.stderr.strip() == f"flexrr: error: this needs the '{extra}' extra: pip install 'flexrr[{extra}]'"
    )


def test_the_default_backend_needs_no_extra(tmp_path: object) -> None:
    code = (
        "import sys; sys.modules['z3'] = None; sys.modules['matplotlib'] = None\n"
        "from flexrr.cli.main import main\n"
        "raise SystemExit(main(['reconfigure', 'zenotravel', 'fig6-7', 'fig6-7', '--state', 'fig6-8', '--step', '3']))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=str(tmp_path))
    assert done.returncode == 0, done.stderr

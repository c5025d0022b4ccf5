"""The README's commands work as written: the quick start, and every ``flexrr`` line of its examples."""

from __future__ import annotations

import os
import re
import shlex
from pathlib import Path

import pytest

from conftest import ROOT, run_cli

README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"```sh\n(.*?)```", README, re.S)


def test_quick_start_is_two_commands() -> None:
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```sh\n(.*?)```", section, re.S)
    assert len(commands) == 2
    assert "pip install" in commands[0] and commands[0].strip().endswith("flexrr demo")
    assert "pip install" in commands[1] and commands[1].strip().endswith("pytest")
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pytest" in ci and "pip install" in ci


def test_quick_start_demo_runs(tmp_path: Path) -> None:
    code, out, err = run_cli("demo", "--out", str(tmp_path / "demo"))
    assert code == 0, err
    assert "Demo summary" in out


LINES = [
    line.strip() for block in BLOCKS for line in block.splitlines() if line.strip().startswith("flexrr ")
]


def test_the_readme_has_examples() -> None:
    assert len(LINES) >= 8


@pytest.mark.parametrize("line", [ln for ln in LINES if not ln.startswith("flexrr demo")])
def test_readme_command(line: str, tmp_path: Path) -> None:
    old = os.getcwd()
    os.chdir(tmp_path)
    try:
        code, out, err = run_cli(*shlex.split(line)[1:])
    finally:
        os.chdir(old)
    assert code in (0, 1), err  # 1 is a legitimate answer (e.g. a partially valid plan); 2 would be bad input
    assert out

"""Shared fixtures: where the public benchmarks are, and a CLI runner."""

from __future__ import annotations

import io
import json
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Any

import pytest

from flexrr.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = ROOT.parent / "shared" / "benchmarks"
if not BENCHMARKS.is_dir():  # CI lays shared/ beside the clone
    BENCHMARKS = ROOT.parent.parent / "shared" / "benchmarks"


def benchmarks() -> Path:
    if not BENCHMARKS.is_dir():
        pytest.skip("../shared/benchmarks is not present")
    return BENCHMARKS


def run_cli(*args: str) -> tuple[int, str, str]:
    """Run ``flexrr ARGS`` in-process; return (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse usage errors
            code = int(exc.code or 0)
    return code, out.getvalue(), err.getvalue()


def run_json(*args: str) -> tuple[int, Any]:
    code, out, err = run_cli(*args, "--json")
    assert out, f"no output (exit {code}): {err}"
    return code, json.loads(out)

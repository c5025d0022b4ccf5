"""A default ``pip install .`` (no extras) is lean and runs the core commands as every extra does (issue #13).

    .venv/bin/python bench/install.py [--keep] [--json]

Builds a fresh virtual environment in /tmp, installs the repository without extras, measures its
site-packages (in MB, with and without the pip and setuptools that ``venv`` puts there), and runs
``validate``, ``plan``, ``reconfigure``, ``kernel``, ``run`` and ``demo`` from it. Each command's
standard output is compared with the same command run by the Python running this script (with every
extra, on this checkout's sources: ``PYTHONPATH=src``), after masking what may differ from one run to
the next (times in ms or s, and the padding of the tables they widen). Target: ≤ 80 MB, every command
exits 0 and answers alike. Exit 1 when a target is missed.

Without the ``[milp]`` extra the default ``auto`` backend runs its search alone (see
:mod:`flexrr.recon.backends.auto`): the answers are the same, the ``ms`` they took are not (no HiGHS
to import).
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LIMIT_MB = 80.0
VENV_OWN = ("pip", "setuptools", "_distutils_hack", "pkg_resources", "distutils-precedence.pth")
COMMANDS = {
    "validate": ["validate", "rover", "fig6-2", "fig6-2"],
    "plan": ["plan", "zenotravel", "fig6-7", "--state", "fig6-9", "--quiet"],
    "reconfigure": ["reconfigure", "zenotravel", "fig6-7", "fig6-7", "--state", "fig6-8", "--step", "3"],
    "kernel": ["kernel", "rover", "fig6-2", "fig6-2"],
    "run": ["run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-9"],
    "demo": ["demo", "--out", "demo"],
}
#: A duration as the commands print them ("26.6 ms", "0.030 s", "build 0.0002s").
DURATION = re.compile(r"\d+(?:\.\d+)?(?:e-?\d+)? ?(?:ms|s)\b")


@dataclass(frozen=True, slots=True)
class Ran:
    code: int
    stdout: str
    stderr: str


def size_mb(path: Path) -> float:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file() and not p.is_symlink()) / 1e6


def site_packages(venv: Path) -> Path:
    return next((venv / "lib").glob("python3*/site-packages"))


def masked(text: str) -> str:
    """``text`` without what differs between two runs of one command: durations, and table padding."""
    text = DURATION.sub("<t>", text)
    text = re.sub(r"[─━]+", "─", text)
    return "\n".join(re.sub(r" +", " ", line).rstrip() for line in text.splitlines())


def run_all(command: list[str], env: dict[str, str] | None = None) -> dict[str, Ran]:
    """Every command of :data:`COMMANDS`, run by ``command`` in a directory of its own."""
    ran = {}
    with tempfile.TemporaryDirectory(prefix="flexrr-install-run-") as cwd:
        for name, argv in COMMANDS.items():
            done = subprocess.run([*command, *argv], capture_output=True, text=True, cwd=cwd, env=env)
            ran[name] = Ran(done.returncode, done.stdout, done.stderr)
    return ran


def install(venv: Path) -> tuple[float, float, list[tuple[str, float]]]:
    """Install the repository without extras into a new ``venv``: site-packages MB, venv's own MB, packages."""
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    subprocess.run(
        [str(venv / "bin" / "pip"), "install", "-q", str(ROOT)], check=True, stdout=subprocess.DEVNULL
    )
    site = site_packages(venv)
    own = sum(
        size_mb(p) if p.is_dir() else p.stat().st_size / 1e6
        for p in site.iterdir()
        if p.name.startswith(VENV_OWN)
    )
    packages = sorted(
        (
            (p.name, round(size_mb(p), 1))
            for p in site.iterdir()
            if p.is_dir() and not p.name.endswith("-info")
        ),
        key=lambda item: -item[1],
    )
    return size_mb(site), own, packages


def differences(lean: dict[str, Ran], full: dict[str, Ran]) -> dict[str, list[str]]:
    """Per command, the lines of the masked diff between the lean and the full install's stdout."""
    diffs = {}
    for name in COMMANDS:
        a, b = masked(full[name].stdout).splitlines(), masked(lean[name].stdout).splitlines()
        diff = [line for line in difflib.unified_diff(a, b, "full", "lean", n=0, lineterm="")]
        if diff or full[name].code != lean[name].code:
            diffs[name] = diff or [f"exit {full[name].code} (full) vs {lean[name].code} (lean)"]
    return diffs


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", action="store_true", help="keep the virtual environment")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    venv = Path(tempfile.mkdtemp(prefix="flexrr-install-"))
    try:
        total, own, packages = install(venv)
        lean = run_all([str(venv / "bin" / "flexrr")])
    finally:
        if args.keep:
            print(f"virtual environment kept: {venv}", file=sys.stderr)
        else:
            shutil.rmtree(venv, ignore_errors=True)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    full = run_all([sys.executable, "-m", "flexrr.cli.main"], env)
    codes = {name: ran.code for name, ran in lean.items()}
    for name, ran in lean.items():
        if ran.code != 0:
            print(f"{name}: exit {ran.code}: {ran.stderr.strip()[-300:]}", file=sys.stderr)
    diffs = differences(lean, full)
    met = total - own <= LIMIT_MB and all(code == 0 for code in codes.values()) and not diffs
    if args.json:
        doc = {
            "site_packages_mb": total,
            "without_pip_mb": total - own,
            "limit_mb": LIMIT_MB,
            "packages_mb": dict(packages),
            "exit_codes": codes,
            "differences": diffs,
            "met": met,
        }
        print(json.dumps(doc, indent=2))
    else:
        print(
            f"site-packages {total:.1f} MB ({total - own:.1f} MB without venv's pip/setuptools; limit {LIMIT_MB:g})"
        )
        print("largest: " + ", ".join(f"{n} {s} MB" for n, s in packages[:6]))
        print("exit codes: " + ", ".join(f"{n} {c}" for n, c in codes.items()))
        print(
            "stdout as with every extra: "
            + ", ".join(f"{n} {'no' if n in diffs else 'yes'}" for n in COMMANDS)
        )
        for name, diff in diffs.items():
            print(f"{name}:\n  " + "\n  ".join(diff))
        print("ok" if met else "MISSED")
    return 0 if met else 1


if __name__ == "__main__":
    raise SystemExit(main())

"""A default ``pip install .`` (no extras) is lean and runs the core commands (issue #13).

    .venv/bin/python bench/install.py [--keep] [--json]

Builds a fresh virtual environment in /tmp, installs the repository without extras, measures its
site-packages (in MB, with and without the pip and setuptools that ``venv`` puts there), and runs
``validate``, ``plan``, ``reconfigure``, ``kernel`` and ``run`` from it. Target: ≤ 80 MB, every command
answering as it does with every extra (exit 0). Exit 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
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
}


def size_mb(path: Path) -> float:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file() and not p.is_symlink()) / 1e6


def site_packages(venv: Path) -> Path:
    return next((venv / "lib").glob("python3*/site-packages"))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", action="store_true", help="keep the virtual environment")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    venv = Path(tempfile.mkdtemp(prefix="flexrr-install-"))
    try:
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run(
            [str(venv / "bin" / "pip"), "install", "-q", str(ROOT)],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        site = site_packages(venv)
        total = size_mb(site)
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
        codes = {}
        for name, argv in COMMANDS.items():
            done = subprocess.run(
                [str(venv / "bin" / "flexrr"), *argv], capture_output=True, text=True, cwd=venv
            )
            codes[name] = done.returncode
            if done.returncode != 0:
                print(f"{name}: exit {done.returncode}: {done.stderr.strip()[-300:]}", file=sys.stderr)
    finally:
        if not args.keep:
            shutil.rmtree(venv, ignore_errors=True)
    met = total - own <= LIMIT_MB and all(code == 0 for code in codes.values())
    if args.json:
        doc = {
            "site_packages_mb": total,
            "without_pip_mb": total - own,
            "limit_mb": LIMIT_MB,
            "packages_mb": dict(packages),
            "exit_codes": codes,
            "met": met,
        }
        print(json.dumps(doc, indent=2))
    else:
        print(
            f"site-packages {total:.1f} MB ({total - own:.1f} MB without venv's pip/setuptools; limit {LIMIT_MB:g})"
        )
        print("largest: " + ", ".join(f"{n} {s} MB" for n, s in packages[:6]))
        print("exit codes: " + ", ".join(f"{n} {c}" for n, c in codes.items()))
        print("ok" if met else "MISSED")
    return 0 if met else 1


if __name__ == "__main__":
    raise SystemExit(main())

"""A clone of the repository with no ``../shared`` beside it: what used the shared benchmarks skips or runs.

The repository is cloned (its committed files, plus the working tree's
uncommitted changes to tracked and new files) into a temporary folder that
has no ``shared/`` above it; the clone's own sources are imported
(``PYTHONPATH``), and there: ``flexrr bench kernel-replanning`` runs on the
problems shipped in the package, the whole suite collects, and the test files
that read ``../shared`` pass with their shared-only tests skipped with a
reason.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# the test files that read ../shared/benchmarks (their shared-only tests must skip, the others pass)
SHARED_USERS = (
    "tests/test_corpus.py",
    "tests/test_trajectories.py",
    "tests/test_flatten.py",
    "tests/test_errors.py",
)


def _git(*args: str, cwd: Path = ROOT) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout


@pytest.fixture(scope="module")
def solo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout (nothing to clone)")
    dest = tmp_path_factory.mktemp("solo") / "flexrr"
    _git("clone", "--quiet", "--no-hardlinks", str(ROOT), str(dest))
    changed = _git("ls-files", "--modified", "--others", "--exclude-standard", "-z").split("\0")
    for name in filter(None, changed):
        source = ROOT / name
        if source.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)
        elif not source.exists():
            (dest / name).unlink(missing_ok=True)
    assert not (dest.parent / "shared").exists() and not (dest.parent.parent / "shared").exists()
    return dest


def _run(solo: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(solo / "src"), "FLEXRR_CACHE": str(solo.parent / "cache")}
    return subprocess.run(
        [sys.executable, *args], cwd=solo, env=env, capture_output=True, text=True, timeout=timeout
    )


def test_the_clone_imports_its_own_sources(solo: Path) -> None:
    done = _run(solo, "-c", "import flexrr; print(flexrr.__file__)")
    assert done.returncode == 0, done.stderr
    assert Path(done.stdout.strip()).resolve().is_relative_to(solo.resolve())


def test_kernel_replanning_runs_on_the_shipped_problems(solo: Path) -> None:
    cli = "import sys; from flexrr.cli.main import main; sys.exit(main(sys.argv[1:]))"
    args = ("bench", "kernel-replanning", "--smoke", "--limit", "1", "--budget-scale", "0.4")
    done = _run(solo, "-c", cli, *args, "--workers", "1", "--db", "k.sqlite", "--json", "--quiet")
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)
    assert doc["complete"] and doc["errors"] == 0 and doc["jobs"] > 0


def test_the_suite_collects_and_the_shared_users_skip_with_a_reason(solo: Path) -> None:
    collected = _run(solo, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider")
    assert collected.returncode == 0, collected.stdout[-3000:] + collected.stderr[-3000:]
    done = _run(solo, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", *SHARED_USERS)
    tail = done.stdout[-3000:] + done.stderr[-2000:]
    assert done.returncode == 0, tail
    assert "FAILED" not in done.stdout and "ERROR" not in done.stdout, tail
    assert "SKIPPED" in done.stdout and "../shared/benchmarks is not present" in done.stdout, tail

"""A command that needs a missing extra says which ``pip install`` adds it, in one line, exit 2."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RECONFIGURE = ["reconfigure", "zenotravel", "fig6-7", "fig6-7", "--state", "fig6-8", "--step", "3"]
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
    ("highspy", "milp", [*RECONFIGURE, "--backend", "milp"]),
    ("highspy", "milp", [*RECONFIGURE, "--backend", "portfolio"]),
    ("highspy", "milp", [*RECONFIGURE, "--most-slack"]),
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


#: What a default install lacks: every extra's modules.
EXTRAS_MODULES = ("z3", "matplotlib", "highspy", "numpy", "scipy", "skimage", "unified_planning")


def _without(tmp_path: object, missing: tuple[str, ...], argv: list[str]) -> str:
    """The standard output of ``flexrr ARGV`` (which must exit 0) with ``missing`` not importable."""
    code = (
        f"import sys; sys.modules.update(dict.fromkeys({missing!r}))\n"
        "from flexrr.cli.main import main\n"
        f"raise SystemExit(main({argv!r}))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=str(tmp_path))
    assert done.returncode == 0, done.stderr
    return done.stdout


def _reconfigure(tmp_path: object, missing: tuple[str, ...]) -> str:
    return _without(tmp_path, missing, RECONFIGURE).split("  model:")[0]  # the model's line has the times


@pytest.mark.parametrize(
    "argv",
    [
        ["validate", "rover", "fig6-2", "fig6-2"],
        ["plan", "zenotravel", "fig6-7", "--state", "fig6-9", "--quiet"],
        ["kernel", "rover", "fig6-2", "fig6-2"],
        ["run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-9"],
    ],
)
def test_the_core_commands_need_no_extra(argv: list[str], tmp_path: object) -> None:
    assert _without(tmp_path, EXTRAS_MODULES, argv).strip()


def test_the_default_backend_needs_no_extra_and_answers_alike(tmp_path: object) -> None:
    """Without z3, HiGHS, numpy and matplotlib the default ``auto`` backend gives the same reconfiguration."""
    lean = _reconfigure(tmp_path, EXTRAS_MODULES)
    assert "reconfigured" in lean and "zoom → cruise" in lean
    assert lean == _reconfigure(tmp_path, ())


def _pyproject() -> dict[str, object]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_the_core_needs_only_lark_and_rich() -> None:
    project = _pyproject()["project"]
    assert isinstance(project, dict)
    names = sorted(d.split(">")[0].split("<")[0].split("[")[0] for d in project["dependencies"])
    assert names == ["lark", "rich"]


@pytest.mark.parametrize(
    ("extra", "package"),
    [
        ("milp", "highspy"),
        ("smt", "z3-solver"),
        ("figures", "matplotlib"),
        ("acts", "scipy"),
        ("up", "unified-planning"),
        ("enhsp", "up-enhsp"),
    ],
)
def test_each_extra_installs_what_it_names_and_dev_has_them_all(extra: str, package: str) -> None:
    project = _pyproject()["project"]
    assert isinstance(project, dict)
    extras = project["optional-dependencies"]
    assert any(d.startswith(package) for d in extras[extra])
    dev = next(d for d in extras["dev"] if d.startswith("flexrr["))
    assert extra in dev.removeprefix("flexrr[").rstrip("]").split(",")

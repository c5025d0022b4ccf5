"""The house limits on functions (no function over 80 lines, none with more than 7 parameters), measured with ``ast``.

A function's length runs from its ``def`` line to its last line (decorators
aside, nested functions included); its parameters are the positional and
keyword-only ones, without a leading ``self`` or ``cls`` and without
``*args`` / ``**kwargs``. Nested functions and methods are measured too.

    python bench/function_sizes.py                # every offender in src/
    python bench/function_sizes.py --all 60       # every function of 60 lines or more, longest first

``tests/test_function_size.py`` asserts the limits on all of ``src/`` and
imports :func:`measure` from here.
"""

from __future__ import annotations

import argparse
import ast
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MAX_LINES = 80
MAX_PARAMETERS = 7


@dataclass(frozen=True, slots=True)
class Function:
    """One function or method: where it is, how long it is, how many parameters it takes."""

    path: str  # relative to the repository root
    line: int
    name: str  # qualified: Class.method, outer.inner
    lines: int
    parameters: int

    @property
    def offends(self) -> bool:
        return self.lines > MAX_LINES or self.parameters > MAX_PARAMETERS

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.name}: {self.lines} lines, {self.parameters} parameters"


def _parameters(node: ast.FunctionDef | ast.AsyncFunctionDef, in_class: bool) -> int:
    names = [a.arg for a in (*node.args.posonlyargs, *node.args.args)]
    if in_class and names and names[0] in ("self", "cls"):
        names = names[1:]
    return len(names) + len(node.args.kwonlyargs)


def _functions(tree: ast.AST, path: str, prefix: str = "", in_class: bool = False) -> list[Function]:
    out: list[Function] = []
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            name = prefix + node.name
            size = (node.end_lineno or node.lineno) - node.lineno + 1
            out.append(Function(path, node.lineno, name, size, _parameters(node, in_class)))
            out += _functions(node, path, name + ".", False)
        elif isinstance(node, ast.ClassDef):
            out += _functions(node, path, prefix + node.name + ".", True)
        else:
            out += _functions(node, path, prefix, in_class)
    return out


def measure(folder: Path) -> list[Function]:
    """Every function under ``folder`` (a directory of ``.py`` files), in file and line order."""
    out: list[Function] = []
    for file in sorted(folder.rglob("*.py")):
        tree = ast.parse(file.read_text(encoding="utf-8"), str(file))
        out += _functions(tree, str(file.relative_to(ROOT)))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--all", type=int, metavar="LINES", help="list every function of LINES lines or more")
    parser.add_argument("folder", nargs="?", default=str(ROOT / "src"), help="what to walk (default: src/)")
    args = parser.parse_args(argv)
    functions = measure(Path(args.folder).resolve())
    if args.all is not None:
        chosen = sorted((f for f in functions if f.lines >= args.all), key=lambda f: -f.lines)
    else:
        chosen = [f for f in functions if f.offends]
    for f in chosen:
        print(f)
    offenders = sum(f.offends for f in functions)
    print(
        f"{len(functions)} functions, {offenders} over {MAX_LINES} lines or {MAX_PARAMETERS} parameters,"
        f" longest {max((f.lines for f in functions), default=0)} lines"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

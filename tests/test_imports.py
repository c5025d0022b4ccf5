"""The import graph of ``src/flexrr`` has no cycle (function-level imports included), and the CLI is lazy."""

from __future__ import annotations

import argparse
import ast
import subprocess
import sys
from pathlib import Path

import flexrr
from flexrr.cli import main as cli

SRC = Path(flexrr.__file__).parent


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST, module: str, is_package: bool, known: set[str]) -> set[str]:
    """Every flexrr module ``tree`` imports at run time, at any depth (``if TYPE_CHECKING:`` aside)."""
    found: set[str] = set()
    stack: list[ast.AST] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node):
            stack.extend(node.orelse)
            continue
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                package = module.split(".") if is_package else module.split(".")[:-1]
                package = package[: len(package) - node.level + 1]
                base = ".".join([*package, *([base] if base else [])])
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.add(sub if sub in known else base)
        stack.extend(ast.iter_child_nodes(node))
    return {name for name in found if name in known and name != module}


def import_graph() -> dict[str, set[str]]:
    modules = _modules()
    known = set(modules)
    return {
        name: _imports(ast.parse(path.read_text(encoding="utf-8")), name, path.name == "__init__.py", known)
        for name, path in modules.items()
    }


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iteratively)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    found: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_the_graph_sees_function_level_imports() -> None:
    graph = import_graph()
    assert "flexrr.cli.common" in graph["flexrr.cli.validate_cmd"]
    assert "flexrr.kernel.support" in graph["flexrr.supervise.loop"]  # imported inside a function
    assert "flexrr.loading" in graph["flexrr.cli.common"]  # likewise


def test_cycles_are_found() -> None:
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle() -> None:
    assert cycles(import_graph()) == []


def test_commands_import_nothing_from_the_command_table() -> None:
    graph = import_graph()
    assert not [m for m, deps in graph.items() if "flexrr.cli.main" in deps]


def test_top_level_help_lists_every_command_with_its_own_help() -> None:
    full = cli.build_parser()
    sub = next(a for a in full._actions if isinstance(a, argparse._SubParsersAction))
    own = {c.dest: c.help for c in sub._choices_actions}
    assert own == {name: entry.help for name, entry in cli.COMMANDS.items()}
    lazy = cli.build_parser(None).format_help()
    for name, entry in cli.COMMANDS.items():
        assert name in lazy and entry.help.split()[0] in lazy


def _loaded_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", f"{code}\nimport sys\nprint(' '.join(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return set(out.split())


def test_the_command_table_imports_no_command() -> None:
    loaded = _loaded_after("import flexrr.cli.main")
    assert not {m for m in loaded if m.endswith("_cmd")}
    assert not {"lark", "rich", "numpy", "highspy"} & loaded


def test_a_command_imports_only_its_own_module() -> None:
    code = "from flexrr.cli.main import main\nmain(['validate', 'rover', 'fig6-2', 'fig6-2', '--json'])"
    loaded = _loaded_after(code)
    assert {m for m in loaded if m.endswith("_cmd")} == {"flexrr.cli.validate_cmd"}
    assert not {"matplotlib", "z3", "scipy", "numpy", "highspy", "rich"} & loaded  # --json prints no table


def test_front_door_names_stay_functions_after_the_subpackages_are_imported() -> None:
    code = (
        "import flexrr, flexrr.plan.planner, flexrr.supervise.loop\n"
        "print(flexrr.plan.__module__, flexrr.supervise.__module__, callable(flexrr.load_text))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["flexrr.plan.planner", "flexrr.supervise.loop", "True"]

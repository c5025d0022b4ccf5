"""No untyped JSON (``dict[str, Any]``, ``Mapping[str, Any]``) crosses a module boundary in supervise/, recon/, experiment/.

Read with ``ast``: every public function's and method's parameters and return, every public type alias,
and every field of a public class (dataclasses included) — nested functions and ``_private`` names are
not a module's boundary. The few places that *are* JSON edges — where a record becomes JSON or is read
back, at a file, a pipe, a database or an ``--json`` printer — are listed in :data:`EDGES`, each with why.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "src" / "flexrr"
PACKAGES = ("supervise", "recon", "experiment")
UNTYPED = re.compile(r"\b(?:dict|Dict|Mapping|MutableMapping)\[str, (?:typing\.)?Any\]")

#: (module, qualified name) → why it may take or give untyped JSON.
EDGES: dict[tuple[str, str], str] = {
    ("supervise.log", "EventLog.__init__"): "the event log's listener receives each JSON line as written",
    (
        "supervise.log",
        "EventLog.write",
    ): "the event log: a JSON event (start, summary, ActS's) is written as is",
    ("supervise.log", "EventLog.events"): "the event log keeps the JSON lines it wrote",
    ("supervise.log", "event_json"): "the event log: a record or a JSON event made the line's JSON",
    ("supervise.ipc_log", "IpcEventLog.write"): "the event log (IPC form), as EventLog.write",
    ("experiment.job", "Job.as_json"): "a job crosses to the worker process as one JSON line",
    ("experiment.job", "Job.from_json"): "a job read back from the worker's JSON line",
}


def _modules() -> Iterator[tuple[str, ast.Module]]:
    for package in PACKAGES:
        for path in sorted((SRC / package).rglob("*.py")):
            name = ".".join(path.relative_to(SRC).with_suffix("").parts).removesuffix(".__init__")
            yield name, ast.parse(path.read_text(encoding="utf-8"), str(path))


def _public(name: str) -> bool:
    return not name.startswith("_") or (name.startswith("__") and name.endswith("__"))


def _signature(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> list[ast.expr]:
    a = fn.args
    args = [*a.posonlyargs, *a.args, *a.kwonlyargs, *(x for x in (a.vararg, a.kwarg) if x is not None)]
    return [x.annotation for x in args if x.annotation is not None] + ([fn.returns] if fn.returns else [])


def _untyped(nodes: list[ast.expr]) -> bool:
    return any(UNTYPED.search(ast.unparse(n)) for n in nodes)


def _members(cls: ast.ClassDef) -> Iterator[tuple[str, list[ast.expr]]]:
    """A public class's public methods, its fields, and the attributes its methods declare (``self.x: T``)."""
    for item in cls.body:
        if isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef) and _public(item.name):
            yield f"{cls.name}.{item.name}", _signature(item)
            for sub in ast.walk(item):
                attribute = sub.target if isinstance(sub, ast.AnnAssign) else None
                if (
                    isinstance(sub, ast.AnnAssign)
                    and isinstance(attribute, ast.Attribute)
                    and _public(attribute.attr)
                ):
                    yield f"{cls.name}.{attribute.attr}", [sub.annotation]
        elif (
            isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name) and _public(item.target.id)
        ):
            yield f"{cls.name}.{item.target.id}", [item.annotation]


def boundary(tree: ast.Module) -> Iterator[tuple[str, list[ast.expr]]]:
    """(qualified name, the annotations it shows other modules) of every public thing of a module."""
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and _public(node.name):
            yield node.name, _signature(node)
        elif (
            isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)
        ):
            if _public(node.targets[0].id):
                yield node.targets[0].id, [node.value]  # a type alias (or a constant: no annotation in it)
        elif (
            isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and _public(node.target.id)
        ):
            yield node.target.id, [node.annotation]
        elif isinstance(node, ast.ClassDef) and _public(node.name):
            yield from _members(node)


def crossings() -> dict[tuple[str, str], str]:
    """Every public signature, alias or field with untyped JSON: (module, name) → the annotation."""
    found = {}
    for module, tree in _modules():
        for name, nodes in boundary(tree):
            if _untyped(nodes):
                found[(module, name)] = "; ".join(
                    ast.unparse(n) for n in nodes if UNTYPED.search(ast.unparse(n))
                )
    return found


def test_no_untyped_json_crosses_a_module_boundary() -> None:
    unexpected = {k: v for k, v in crossings().items() if k not in EDGES}
    assert not unexpected, "\n".join(f"{m}:{n}: {a}" for (m, n), a in sorted(unexpected.items()))


def test_every_listed_edge_still_exists_and_says_why() -> None:
    found = crossings()
    stale = [k for k in EDGES if k not in found]
    assert not stale, f"edges that take no untyped JSON any more (drop them from EDGES): {stale}"
    assert all(len(why) > 20 for why in EDGES.values())


def test_the_check_sees_what_it_looks_for() -> None:
    tree = ast.parse(
        "from dataclasses import dataclass\n"
        "def f(x: dict[str, Any]) -> int: ...\n"
        "def g() -> Mapping[str, Any] | None: ...\n"
        "def _h(x: dict[str, Any]) -> None: ...\n"
        "Alias = Callable[[dict[str, Any]], None]\n"
        "@dataclass\nclass R:\n    doc: Mapping[str, Any]\n    ok: Mapping[str, object]\n"
        "    def m(self) -> dict[str, Any]: ...\n"
        "class _P:\n    def m(self) -> dict[str, Any]: ...\n"
    )
    flagged = {name for name, nodes in boundary(tree) if _untyped(nodes)}
    assert flagged == {"f", "g", "Alias", "R.doc", "R.m"}

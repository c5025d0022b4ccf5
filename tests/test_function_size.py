"""The house limits on functions: none over 80 lines, none with more than 7 parameters (see bench/function_sizes.py).

Asserted for every function and method of ``src/`` (``CHECKED``).
"""

from __future__ import annotations

import ast
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src"
#: Where the limits hold and are asserted: all of src/.
CHECKED = ("src/",)


def _sizes() -> ModuleType:
    spec = importlib.util.spec_from_file_location("function_sizes", ROOT / "bench" / "function_sizes.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


SIZES = _sizes()


def test_the_measure_counts_lines_and_parameters() -> None:
    """The walker measures what the limits mean: def to last line, self/cls and *args/**kwargs not counted."""
    folder = SRC / "flexrr" / "generate"
    functions = SIZES.measure(folder)
    assert functions and all(f.path.startswith("src/flexrr/generate/") for f in functions)
    probe = SIZES._functions(  # a 4-line method with 2 parameters, a nested function with 3
        ast.parse(
            "class A:\n"
            "    def m(self, a, *args, b=1, **kw):\n"
            "        def inner(x, y, z):\n"
            "            return x\n"
            "        return a\n"
        ),
        "probe.py",
    )
    assert [(f.name, f.lines, f.parameters) for f in probe] == [("A.m", 4, 2), ("A.m.inner", 2, 3)]


def test_no_function_in_src_breaks_the_limits() -> None:
    functions = SIZES.measure(SRC)
    assert len({f.path for f in functions}) > 100  # every module of src/ is measured, not a part
    offenders = [str(f) for f in functions if f.offends and f.path.startswith(CHECKED)]
    assert not offenders, "\n".join(offenders)

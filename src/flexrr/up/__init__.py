"""flexrr inside Unified Planning: engines ``flexrr`` (OneshotPlanner, PlanValidator) and ``flexrr-repair``.

Needs the extra: ``pip install 'flexrr[up]'``. Importing this package, or
calling :func:`register`, adds the engines to UP's factory, after which
``OneshotPlanner(name="flexrr")``, ``PlanValidator(name="flexrr")`` and
``PlanRepairer(name="flexrr-repair")`` work. flexrr also declares them as
entry points in the group ``unified_planning.engines`` (name → module:class)
for tools that read it; UP 1.3's factory itself reads only its built-in
table and ``up.ini`` files.
"""

from __future__ import annotations

from typing import Any

try:
    import unified_planning  # noqa: F401
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise ImportError("flexrr.up needs Unified Planning: pip install 'flexrr[up]'") from exc

#: engine name → (module, class), as UP's factory takes them.
ENGINES: dict[str, tuple[str, str]] = {
    "flexrr": ("flexrr.up.engines", "FlexrrEngine"),
    "flexrr-repair": ("flexrr.up.engines", "FlexrrRepairer"),
}


def register(environment: Any = None) -> list[str]:
    """Add flexrr's engines to the factory of ``environment`` (default UP's global one); returns their names."""
    from unified_planning.environment import get_environment

    factory = get_environment(environment).factory
    for name, (module, cls) in ENGINES.items():
        if name not in factory.engines:
            factory.add_engine(name, module, cls)
    return list(ENGINES)


register()

__all__ = ["ENGINES", "register"]

"""flexrr: robust execution of plans that consume continuous resources.

The user API, imported on first use so that ``import flexrr`` stays cheap::

    import flexrr
    run = flexrr.load("zenotravel", "fig6-7", "fig6-7", state="fig6-8")
    prediction = flexrr.predict(run.task, run.plan, run.state, 3)
"""

from __future__ import annotations

from importlib import import_module

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing: `import flexrr` stays cheap

__version__ = "0.1.0"

_EXPORTS = {
    "load": "flexrr.loading",
    "load_text": "flexrr.loading",
    "Loaded": "flexrr.loading",
    "predict": "flexrr.simulate.predict",
    "Prediction": "flexrr.simulate.predict",
    "Status": "flexrr.simulate.predict",
    "reconfigure": "flexrr.recon.reconfigure",
    "Answer": "flexrr.recon.result",
    "ReconResult": "flexrr.recon.result",
    "plan": "flexrr.plan.planner",
    "PlanResult": "flexrr.plan.planner",
    "PlanStatus": "flexrr.plan.planner",
    "supervise": "flexrr.supervise.loop",
    "Config": "flexrr.supervise.loop",
    "RunSummary": "flexrr.supervise.loop",
    "FlexrrError": "flexrr.errors",
    "InputError": "flexrr.errors",
}

__all__ = ["__version__", *_EXPORTS]

# ``plan`` and ``supervise`` are also the names of subpackages, and importing a subpackage for the first
# time sets it as an attribute here, hiding the function. Import both (their __init__ files are empty)
# now and drop the attributes, so that ``flexrr.plan`` and ``flexrr.supervise`` stay the functions.
for _name in ("plan", "supervise"):
    import_module(f"flexrr.{_name}")
    globals().pop(_name, None)

if TYPE_CHECKING:
    from typing import Any

    from flexrr.errors import FlexrrError, InputError  # noqa: F401
    from flexrr.loading import Loaded, load, load_text  # noqa: F401
    from flexrr.plan.planner import PlanResult, PlanStatus, plan  # noqa: F401
    from flexrr.recon.reconfigure import reconfigure  # noqa: F401
    from flexrr.recon.result import Answer, ReconResult  # noqa: F401
    from flexrr.simulate.predict import Prediction, Status, predict  # noqa: F401
    from flexrr.supervise.loop import Config, RunSummary, supervise  # noqa: F401


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'flexrr' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value

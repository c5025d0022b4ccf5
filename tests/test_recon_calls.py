"""How much work ReCon does on one supervised run, counted (issue #13, item 2).

On ``flexrr run zenotravel fig6-7 fig6-7 --events fig6-9`` the supervisor
builds one :class:`~flexrr.recon.dmap.Dmap` per plan version and ReCon
predicts each candidate plan at most once, with backends built once per
process. Run as a script, the file prints the counts (``python
tests/test_recon_calls.py``), which is how the figures before the
restructuring were taken.
"""

from __future__ import annotations

import contextlib
import io
import sys
import traceback
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

RUN = ["run", "zenotravel", "fig6-7", "fig6-7", "--events", "fig6-9"]


@dataclass
class Counts:
    reconfigure: int = 0
    solve_instance: int = 0
    dmaps: int = 0
    backends: int = 0
    predictions: int = 0
    #: ReCon's predictions (made from a frame of flexrr.recon) by candidate: (plan, step, state)
    recon_predictions: Counter[Any] = field(default_factory=Counter)
    plan_versions: int = 1


def _replace_everywhere(original: Any, wrapper: Any) -> list[tuple[Any, str, Any]]:
    """Point every flexrr module's name for ``original`` to ``wrapper``; what to undo."""
    undo = []
    for name, module in list(sys.modules.items()):
        if not name.startswith("flexrr") or module is None:
            continue
        for attr, value in list(vars(module).items()):
            if value is original:
                setattr(module, attr, wrapper)
                undo.append((module, attr, original))
    return undo


def _counted(counts: Counts, key: str, original: Callable[..., Any]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        setattr(counts, key, getattr(counts, key) + 1)
        return original(*args, **kwargs)

    return wrapper


def _from_recon() -> bool:
    return any(f.filename.replace("\\", "/").find("/flexrr/recon/") >= 0 for f in traceback.extract_stack())


@contextlib.contextmanager
def counting() -> Iterator[Counts]:
    import flexrr.cli.main  # noqa: F401  (every module the run uses, loaded before patching)
    import flexrr.recon.backends as backends
    import flexrr.simulate.predict as sp
    from flexrr.recon import dmap, reconfigure
    from flexrr.recon.backends.auto import AutoBackend
    from flexrr.recon.backends.milp import MilpBackend
    from flexrr.recon.backends.search import SearchBackend
    from flexrr.recon.backends.smt import SmtBackend

    counts = Counts()
    undo: list[tuple[Any, str, Any]] = []
    predict = sp.predict

    def counted_predict(task: Any, plan: Any, state: Any = None, start: int = 0, trace: bool = False) -> Any:
        counts.predictions += 1
        if _from_recon():
            counts.recon_predictions[(plan, start, state)] += 1
        return predict(task, plan, state, start, trace)

    undo += _replace_everywhere(predict, counted_predict)
    undo += _replace_everywhere(
        reconfigure.reconfigure, _counted(counts, "reconfigure", reconfigure.reconfigure)
    )
    solve = (
        getattr(sys.modules.get("flexrr.recon.solve"), "solve_instance", None) or reconfigure.solve_instance
    )
    undo += _replace_everywhere(solve, _counted(counts, "solve_instance", solve))
    for cls, attr in [(dmap.Dmap, "dmaps")] + [
        (c, "backends") for c in (AutoBackend, MilpBackend, SearchBackend, SmtBackend)
    ]:
        undo.append((cls, "__init__", cls.__dict__.get("__init__")))
        cls.__init__ = _counted(counts, attr, cls.__init__)
    if hasattr(backends, "_BUILT"):
        undo.append((backends, "_BUILT", backends._BUILT))
        backends._BUILT = {}
    try:
        yield counts
    finally:
        for owner, attr, value in reversed(undo):
            if value is None:
                delattr(owner, attr)
            else:
                setattr(owner, attr, value)


def run_counted() -> Counts:
    from flexrr.cli.main import main

    with counting() as counts, contextlib.redirect_stdout(io.StringIO()) as out:
        code = main([*RUN, "--json"])
    assert code == 0, out.getvalue()
    import json

    summary = json.loads(out.getvalue())
    counts.plan_versions = 1 + summary.get("reconfigurations", 0) + summary.get("replans", 0)
    return counts


def test_one_dmap_per_plan_version_one_prediction_per_candidate_backends_once() -> None:
    counts = run_counted()
    assert counts.reconfigure == 5  # one per supervisor request (the policy does not call it again)
    assert 1 <= counts.dmaps <= counts.plan_versions
    assert max(counts.recon_predictions.values()) == 1
    assert counts.backends <= 5  # auto (with its search, bounded search and MILP) and the tie-break's MILP
    assert counts.solve_instance <= 16


if __name__ == "__main__":
    c = run_counted()
    per = c.recon_predictions.values()
    print(
        f"reconfigure calls {c.reconfigure}, Dmap builds {c.dmaps} (plan versions {c.plan_versions}), "
        f"solve_instance calls {c.solve_instance}, backend objects {c.backends}, predictions {c.predictions} "
        f"(by ReCon {sum(per)}, most per candidate {max(per, default=0)})"
    )

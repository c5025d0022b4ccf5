"""Time budgets hold end to end (issue #16): one Deadline from the command's start, checked in every phase.

No test asserts a tight wall-clock bound: the clock is counted or faked, and
the few wall-clock checks leave seconds of room.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable
from importlib.machinery import ModuleSpec
from importlib.util import spec_from_loader
from types import ModuleType
from typing import Any

import pytest

from conftest import run_cli, run_json
from flexrr.deadline import Deadline, OutOfTime, alarm, budget, held_alarm
from flexrr.errors import UsageError
from flexrr.loading import load
from flexrr.plan.planner import PlanStatus, plan
from flexrr.plan.relaxed import RelaxedTask
from flexrr.recon.backends import BACKEND_NAMES, BACKENDS, solvers
from flexrr.recon.dmap import Dmap, DmapInstance
from flexrr.recon.reconfigure import reconfigure
from flexrr.recon.result import Answer, Request
from flexrr.supervise.environment import SimulatedEnvironment
from flexrr.supervise.loop import Config, Supervisor
from flexrr.task.ground import ground
from recon_cases import generated_case


class Ticks:
    """A fake clock: every reading advances it by ``step`` seconds, and the readings are counted."""

    def __init__(self, step: float = 1.0) -> None:
        self.now = 0.0
        self.step = step
        self.reads = 0

    def __call__(self) -> float:
        self.reads += 1
        self.now += self.step
        return self.now


# ---------------------------------------------------------------- the Deadline type


def test_deadline_counts_down_on_its_clock() -> None:
    clock = Ticks(1.0)
    d = Deadline.after(10.0, clock)  # read 1: now 1, due at 11
    assert d.at == 11.0
    assert d.left() == 9.0  # read 2: now 2
    assert not d.expired()
    assert d.within(2.0).at == 6.0  # now 4 + 2
    assert d.within(100.0).at == 11.0  # now 5; never later than the deadline itself
    assert d.share(0.5).at == 8.5  # now 6, half of the 5 s left
    assert d.ms_left() == 4000  # now 7
    for _ in range(5):
        clock()
    assert d.expired() and d.left() == 0.0
    with pytest.raises(OutOfTime):
        d.check()


def test_no_deadline_never_expires() -> None:
    d = Deadline.none()
    assert not d.expired() and d.left() == math.inf and d.ms_left() == 2**31 - 1
    d.check()


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, -1.0, 0.0])
def test_budgets_must_be_positive_and_finite(value: float) -> None:
    with pytest.raises(UsageError):
        budget(value, "--timeout")
    assert budget(0.25) == 0.25


def test_a_nan_budget_is_refused_by_the_library() -> None:
    with pytest.raises(ValueError):
        Deadline.after(math.nan)


COMMANDS = {
    "plan --timeout": ("plan", "rover", "fig6-2", "--timeout"),
    "reconfigure --timeout": ("reconfigure", "zenotravel", "fig6-7", "fig6-7", "--step", "3", "--timeout"),
    "run --recon-budget": ("run", "rover", "fig6-2", "fig6-2", "--recon-budget"),
    "run --replan-budget": ("run", "rover", "fig6-2", "fig6-2", "--replan-budget"),
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "-1", "0", "soon"])
def test_every_budget_flag_refuses_unusable_budgets(command: str, value: str) -> None:
    *words, flag = COMMANDS[command]
    code, _, err = run_cli(*words, f"{flag}={value}")
    assert code == 2, err
    assert "budget" in err or "seconds" in err
    assert "Traceback" not in err


# ---------------------------------------------------------------- every phase checks the clock


@pytest.fixture(scope="module")
def rover40() -> tuple[Any, Any]:
    return generated_case("rover", 40, 1)


def test_grounding_checks_the_clock_often_and_stops(rover40: tuple[Any, Any]) -> None:
    task, _ = rover40
    counting = Ticks(0.0)
    ground(task.domain, task.problem, deadline=Deadline(math.inf, counting))
    assert counting.reads >= len(task.actions) // 16  # at least every 16 ground actions
    clock = Ticks(1.0)
    with pytest.raises(OutOfTime):
        ground(task.domain, task.problem, deadline=Deadline(20.0, clock))
    assert clock.reads <= 21  # stopped at the first reading past the deadline


def test_the_relaxed_task_checks_the_clock_while_it_is_built(rover40: tuple[Any, Any]) -> None:
    task, _ = rover40
    clock = Ticks(1.0)
    with pytest.raises(OutOfTime):
        RelaxedTask(task, Deadline(3.0, clock))
    assert clock.reads <= 4


def test_search_checks_the_clock_at_every_expansion(rover40: tuple[Any, Any]) -> None:
    task, _ = rover40
    plan(task, timeout_s=60.0)  # compile the planning view once, outside the fake clock
    for limit in (5.0, 40.0):
        clock = Ticks(1.0)
        result = plan(task, timeout_s=Deadline(limit, clock))
        assert result.status is PlanStatus.TIMEOUT
        assert result.expanded <= limit  # one reading at least per expansion


def test_an_expired_deadline_is_answered_timeout_at_once(rover40: tuple[Any, Any]) -> None:
    task, steps = rover40
    gone = Deadline(0.0)
    t0 = time.perf_counter()
    assert plan(task, timeout_s=gone).status is PlanStatus.TIMEOUT
    for backend in BACKEND_NAMES:
        assert (
            reconfigure(task, steps, 0, task.init, backend=backend, timeout_s=gone).status is Answer.TIMEOUT
        )
    assert time.perf_counter() - t0 < 10.0  # generous: no backend searched


def test_z3_is_given_the_time_left(rover40: tuple[Any, Any], monkeypatch: pytest.MonkeyPatch) -> None:
    z3 = pytest.importorskip("z3")
    task, steps = rover40
    given: list[int] = []
    original: Callable[..., Any] = z3.Solver.set

    def spy(self: Any, *args: Any, **kwargs: Any) -> Any:
        if args and args[0] == "timeout":
            given.append(int(args[1]))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(z3.Solver, "set", spy)
    reconfigure(task, steps, 0, task.init, backend="smt", timeout_s=5.0)
    assert given and all(0 < ms <= 5000 for ms in given)


def test_highs_is_given_the_time_left(rover40: tuple[Any, Any], monkeypatch: pytest.MonkeyPatch) -> None:
    from flexrr.recon.backends import milp

    task, steps = rover40
    given: list[float] = []
    original = milp._Solver.optimise

    def spy(self: Any) -> Any:
        before = self.h.setOptionValue

        def record(name: str, value: Any) -> Any:
            if name == "time_limit":
                given.append(float(value))
            return before(name, value)

        self.h.setOptionValue = record
        return original(self)

    monkeypatch.setattr(milp._Solver, "optimise", spy)
    reconfigure(task, steps, 0, task.init, backend="milp", timeout_s=5.0)
    assert given and all(0 < s <= 5.0 for s in given)


# ---------------------------------------------------------------- the command's clock starts with the command


def slow_loading(monkeypatch: pytest.MonkeyPatch, seconds: float) -> None:
    """Make reading a problem take ``seconds`` of uninterruptible-looking work (a sleep)."""
    import flexrr.loading

    original = flexrr.loading.load_problem

    def slow(*args: Any, **kwargs: Any) -> Any:
        time.sleep(seconds)
        return original(*args, **kwargs)

    monkeypatch.setattr(flexrr.loading, "load_problem", slow)


def test_plan_counts_loading_in_its_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    slow_loading(monkeypatch, 5.0)
    t0 = time.perf_counter()
    code, doc = run_json("plan", "rover", "fig6-2", "--timeout", "0.3", "--quiet")
    assert code == 1 and doc["status"] == "timeout", doc
    assert time.perf_counter() - t0 < 4.0  # the command stopped at its budget, not after the 5 s read


def test_reconfigure_counts_loading_in_its_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    slow_loading(monkeypatch, 5.0)
    t0 = time.perf_counter()
    args = ("reconfigure", "zenotravel", "fig6-7", "fig6-7", "--state", "fig6-8", "--step", "3")
    code, doc = run_json(*args, "--timeout", "0.3", "--backend", "smt")
    assert code == 1 and doc["answer"] == "timeout", doc
    assert time.perf_counter() - t0 < 4.0


def test_the_alarm_stops_what_cannot_check_the_clock() -> None:
    t0 = time.perf_counter()
    with pytest.raises(OutOfTime), alarm(Deadline.after(0.2)):
        time.sleep(5.0)
    assert time.perf_counter() - t0 < 4.0
    with alarm(Deadline.after(0.5)):
        pass
    time.sleep(0.7)  # the alarm was disarmed on leaving: nothing rings


# ---------------------------------------------------------------- solver imports: inside the budget, when it pays


class SlowImport:
    """A meta path finder that makes importing ``name`` take ``seconds`` (then gives the real module).

    Installed by :func:`slow_import` with the module taken out of ``sys.modules``,
    so that the next import of it is a first import again; ``imports`` counts them.
    """

    def __init__(self, name: str, module: ModuleType, seconds: float) -> None:
        self.name, self.module, self.seconds = name, module, seconds
        self.imports = 0

    def find_spec(self, fullname: str, path: object = None, target: object = None) -> ModuleSpec | None:
        return spec_from_loader(fullname, self) if fullname == self.name else None

    def create_module(self, spec: ModuleSpec) -> ModuleType:
        self.imports += 1
        time.sleep(self.seconds)  # what no clock check can interrupt (as a C extension's start-up)
        return self.module

    def exec_module(self, module: ModuleType) -> None:
        pass


def slow_import(monkeypatch: pytest.MonkeyPatch, name: str, seconds: float) -> SlowImport:
    module = pytest.importorskip(name)
    finder = SlowImport(name, module, seconds)
    monkeypatch.setattr(module, "__spec__", module.__spec__)  # the import replaces it: restored after
    monkeypatch.delitem(sys.modules, name)
    monkeypatch.setattr(sys, "meta_path", [finder, *sys.meta_path])
    return finder


@pytest.fixture(scope="module")
def zeno_instance() -> DmapInstance:
    """The DMAP of the shipped ZenoTravel plan of Fig. 6.7 from the state of Fig. 6.8 before step 3: small."""
    loaded = load("zenotravel", "fig6-7", "fig6-7", "fig6-8")
    assert loaded.plan is not None and loaded.state is not None
    instance = Dmap(loaded.task, loaded.plan).at(3, loaded.state)
    assert instance.infeasible is None and not instance.reads_undefined()  # the backend gets to its solver
    return instance


def test_reconfigure_imports_its_solver_inside_the_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    """The command checks that z3 is installed, but imports it only inside its clock.

    Before, ``flexrr reconfigure --backend smt`` imported z3 before its clock
    started (outside the budget and outside the start-up a user sees with
    ``--help``); here the import takes 3 s and the budget is 0.4 s: the
    answer is ``timeout`` at the budget (the pre-check lets the import start,
    the command's alarm stops it), not after the import.
    """
    slow = slow_import(monkeypatch, "z3", 3.0)
    t0 = time.perf_counter()
    args = ("reconfigure", "zenotravel", "fig6-7", "fig6-7", "--state", "fig6-8", "--step", "3")
    code, doc = run_json(*args, "--timeout", "0.4", "--backend", "smt")
    assert time.perf_counter() - t0 < 2.0  # the 3 s import did not run to its end
    assert code == 1 and doc["answer"] == "timeout", doc
    assert slow.imports <= 1


@pytest.mark.parametrize(("backend", "module"), [("smt", "z3"), ("milp", "highspy")])
def test_a_solver_is_not_imported_when_the_time_left_cannot_pay_for_it(
    zeno_instance: DmapInstance, monkeypatch: pytest.MonkeyPatch, backend: str, module: str
) -> None:
    slow = slow_import(monkeypatch, module, 3.0)
    left = 0.5 * solvers.IMPORT_COST_S[module]
    t0 = time.perf_counter()
    answer = BACKENDS[backend]().solve(zeno_instance, Request(deadline=Deadline.after(left)))
    assert time.perf_counter() - t0 < 2.0
    assert answer.status is Answer.TIMEOUT and "too little time left to load" in answer.detail
    assert slow.imports == 0 and module not in sys.modules


@pytest.mark.parametrize(("backend", "module"), [("smt", "z3"), ("milp", "highspy")])
def test_with_time_enough_the_solver_is_imported_and_runs(
    zeno_instance: DmapInstance, monkeypatch: pytest.MonkeyPatch, backend: str, module: str
) -> None:
    slow = slow_import(monkeypatch, module, 0.05)
    answer = BACKENDS[backend]().solve(zeno_instance, Request(deadline=Deadline.after(30.0)))
    assert slow.imports == 1 and sys.modules[module] is slow.module
    assert answer.status in (Answer.RECONFIGURED, Answer.INFEASIBLE), answer  # a definitive answer


def test_the_pre_check_reads_the_deadline_s_clock() -> None:
    d = Deadline(10.0, Ticks(1.0))  # every reading advances 1 s
    d.require(8.0)  # read at 1: 9 s left
    with pytest.raises(OutOfTime):
        d.require(8.5)  # read at 2: 8 s left
    assert solvers.import_cost(("flexrr",)) == 0.0  # imported: free
    assert (
        solvers.import_cost(("z3", "numpy")) <= solvers.IMPORT_COST_S["z3"] + solvers.IMPORT_COST_S["numpy"]
    )


def test_the_portfolio_starts_no_import_it_cannot_pay_for(
    zeno_instance: DmapInstance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With less time left than z3's import, the portfolio imports it neither before nor after forking."""
    slow = slow_import(monkeypatch, "z3", 3.0)
    t0 = time.perf_counter()
    answer = BACKENDS["portfolio"]().solve(zeno_instance, Request(deadline=Deadline.after(0.05)))
    assert (
        time.perf_counter() - t0 < 2.0
    )  # the workers (each forked with the slow finder) did not wait either
    assert slow.imports == 0 and "z3" not in sys.modules
    assert answer.solver in ("portfolio", "search", "milp", "smt")


def test_a_supervisor_under_a_tight_budget_imports_its_solver_at_its_start(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    slow = slow_import(monkeypatch, "z3", 0.01)
    solvers.preload_for("smt", 30.0)  # a repair of 30 s pays for the import itself
    assert slow.imports == 0
    solvers.preload_for("smt", 0.5)  # one of 0.5 s would lose a fifth of it to the import, or be refused
    assert slow.imports == 1
    loaded = load("zenotravel", "fig6-7", "fig6-7")
    assert loaded.plan is not None
    env = SimulatedEnvironment(loaded.task)
    monkeypatch.delitem(sys.modules, "z3")
    Supervisor(loaded.task, loaded.plan, env, Config(recon_budget_s=30.0, backend="smt"))
    assert slow.imports == 1  # its smallest repair budget (a proactive one, 3 s) pays for it
    Supervisor(loaded.task, loaded.plan, env, Config(recon_budget_s=1.0, backend="smt"))
    assert slow.imports == 2 and "z3" in sys.modules


def test_the_portfolio_starts_no_more_workers_than_the_time_left_pays_for(
    zeno_instance: DmapInstance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Starting a worker takes 1 s here (a fork of a large process on a loaded machine): one is started."""
    import multiprocessing.process

    from flexrr.recon.backends import portfolio

    costs = vars(portfolio).get("_COSTS")
    for name in ("start", "stop") if costs is not None else ():  # measured anew here: restored after
        monkeypatch.setattr(costs, name, getattr(costs, name))
    original = multiprocessing.process.BaseProcess.start
    started: list[str] = []

    def slow_start(self: Any) -> None:
        time.sleep(1.0)
        started.append(self.name)
        original(self)

    monkeypatch.setattr(multiprocessing.process.BaseProcess, "start", slow_start)
    t0 = time.perf_counter()
    answer = BACKENDS["portfolio"]().solve(zeno_instance, Request(deadline=Deadline.after(1.5)))
    assert time.perf_counter() - t0 < 2.5  # not the 3 s of three starts
    assert len(started) == 1
    assert answer.status in (Answer.RECONFIGURED, Answer.TIMEOUT), answer


def test_an_alarm_held_back_rings_when_the_step_ends() -> None:
    """Lark, stopped while it loads its cached tables, builds them again (~1 s): it is not stopped."""
    done = []
    t0 = time.perf_counter()
    with pytest.raises(OutOfTime), alarm(Deadline.after(0.1)):
        with held_alarm():
            time.sleep(0.4)
            done.append(time.perf_counter() - t0)
        done.append(-1.0)  # never reached: the held alarm rings as the step ends
    assert len(done) == 1 and done[0] >= 0.4
    assert time.perf_counter() - t0 < 3.0


def test_the_parser_is_never_stopped_half_loaded(monkeypatch: pytest.MonkeyPatch) -> None:
    """A fake Lark that, like Lark, rebuilds its tables (3 s) when its cached load is interrupted."""
    from flexrr.lang import parse

    class RebuildingLark:
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            try:
                time.sleep(0.4)  # loading the cached tables
            except OutOfTime:
                time.sleep(3.0)  # Lark catches every exception there and builds from the grammar

    parse._parser.cache_clear()
    try:
        with monkeypatch.context() as patch:
            patch.setattr(parse, "Lark", RebuildingLark)
            t0 = time.perf_counter()
            with pytest.raises(OutOfTime), alarm(Deadline.after(0.1)):
                parse._parser()
            assert time.perf_counter() - t0 < 2.0  # rang once the cached tables were in, not inside
    finally:
        parse._parser.cache_clear()  # the real parser again for the next test


def test_an_alarm_is_held_back_while_another_thread_runs() -> None:
    """With a second thread the kernel may deliver SIGALRM through it: the hold must not rely on a signal mask."""
    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=True)
    other.start()
    try:
        test_an_alarm_held_back_rings_when_the_step_ends()
    finally:
        stop.set()
        other.join()

"""Kernel replanning (§8.4.3 of the thesis): plan from the observed state to a kernel, then run the old suffix.

When the plan is not valid at step i from Sⁱ, a *patch* ω is planned from
Sⁱ to Kⁱ (its propositional and numeric parts, as a planning goal) instead
of the goal; ω followed by πᵢ is then valid again (Prop. 5). When no patch is
found within its budget, replanning from scratch (Sⁱ to the goal) takes over,
with a budget of its own.

Beyond the thesis (its §8.6 names it as future work): with ``lookahead`` k
the later kernels Kⁱ⁺¹ … Kⁱ⁺ᵏ are tried as well — a patch to Kʲ replaces
steps i … j−1 — in the order of the estimated length of the repaired plan,
h_FF(Sⁱ, Kʲ) + (n − j), earliest kernel first on ties, all within the same
budget (each attempt gets half of what is left, the last one all of it).
``lookahead=0`` is the thesis' conservative setting.

Also beyond the thesis: with ``shortcut_window`` w > 0 the repaired plan
(patch + old suffix) is shortened by its own kernels, as Fikes' triangle
tables execute the latest kernel that holds (:mod:`flexrr.kernel.shortcut`):
the steps of a detour of the old plan, or of a patch, that the state does
not need are dropped. ``shortcut_window=0`` keeps the patch and the old
suffix as they are.

A bounded price (beyond the thesis): the kernels tried are first checked by
one relaxed exploration from Sⁱ (:mod:`flexrr.kernel.reach`), and the dead
ends among them are never searched; when all are, the repair replans from
scratch at once. With ``race_share`` the kernel attempts that remain are
raced against replanning from scratch (:mod:`flexrr.kernel.race`), so that
a repair costs at most scratch's CPU time plus the kernels' share of it
(after a short head start in which a near kernel is found alone).

Every plan returned has been re-checked with the predictor from Sⁱ; a patch
that fails the check (it cannot, up to rounding, but the check is what
counts) is rejected and the next candidate is tried, and a shortened plan
that fails it is not used (the plan before shortening is returned).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from enum import Enum

from flexrr.deadline import Deadline
from flexrr.kernel.kernel import Kernel, KernelSet
from flexrr.kernel.monitor import classify
from flexrr.kernel.race import race
from flexrr.kernel.reach import relaxed_reachable
from flexrr.kernel.regress import compute_kernels, prepend
from flexrr.kernel.shortcut import shortcut
from flexrr.kernel.substitute import variable
from flexrr.plan import planner
from flexrr.plan.heuristic import NumericRelaxation, planning_goal
from flexrr.plan.planner import PlanStatus, relaxed_task
from flexrr.simulate.predict import Status, predict
from flexrr.task.expr import Linear, NonLinear, NumCondition, NumExpr
from flexrr.task.plan import Plan
from flexrr.task.task import Goal, State, Task


class RepairStatus(Enum):
    ALREADY_VALID = "already-valid"
    PATCHED = "patched"  # a patch to a kernel, followed by the rest of the old plan
    REPLANNED = "replanned"  # a new plan to the goal (from scratch)
    FAILED = "failed"  # no plan within the budgets (or proved unsolvable)


@dataclass(frozen=True, slots=True)
class Attempt:
    """One planning call: towards kernel ``kernel`` (``None``: the goal, from scratch)."""

    kernel: int | None
    estimate: float  # h_FF(Sⁱ, Kʲ) + (n − j); nan for the goal (replanning from scratch)
    # a PlanStatus value, "rejected" (failed the predictor's check), "dead-end" (h = ∞ from the state)
    # or "impossible" (no state satisfies the kernel)
    status: str
    length: int  # of the patch or new plan found (0 if none)
    cpu_s: float
    wall_s: float


@dataclass(frozen=True, slots=True)
class ReplanResult:
    """What a repair returns: the plan to run from the observed state (with its kernels) and how it was found.

    ``plan`` is the patch followed by the old suffix from ``kernel`` on
    (PATCHED), a plan from scratch (REPLANNED) or the old suffix
    (ALREADY_VALID); it is empty when the repair FAILED. ``dropped`` are
    the positions, in the patch followed by the old suffix, of the steps
    the shortcut left out of ``plan``. ``cpu_s`` and ``wall_s`` cover the
    whole repair (ordering, planning, checks).
    """

    status: RepairStatus
    plan: Plan
    patch: Plan
    kernel: int | None
    attempts: tuple[Attempt, ...]
    cpu_s: float
    wall_s: float
    kernels: KernelSet | None
    detail: str = ""
    dropped: tuple[int, ...] = ()


def kernel_goal(task: Task, kernel: Kernel, state: State) -> Goal:
    """Kⁱ as a planning goal: its atoms and comparisons, and its definedness requirements as conditions.

    A fluent that must be defined and is undefined in ``state`` becomes the
    condition ``0·x = 0`` (false while x is undefined); so does each division
    that must be defined. Fluents already defined need no condition: only a
    division by zero could make them undefined again, and the predictor's
    check of the final plan catches that.
    """
    if kernel.impossible is not None:
        return Goal(frozenset(), frozenset(), (), (kernel.impossible,))
    numeric = [c.as_condition() for c in kernel.num.comparisons]
    for f in kernel.num.defined:
        if math.isnan(state.values[f]):
            numeric.append(_defined(variable(f), f"(defined {task.fluents[f]})"))
    for e in kernel.num.defined_exprs:
        numeric.append(_defined(e, "(defined division)"))
    return Goal(kernel.prop.pos, kernel.prop.neg, tuple(numeric))


def _defined(e: NumExpr, text: str) -> NumCondition:
    return NumCondition(NonLinear("*", (Linear(0.0), e)), "=", text)


def _estimate(task: Task, goal: Goal, state: State) -> float:
    relaxed = relaxed_task(task)
    return NumericRelaxation(relaxed, planning_goal(relaxed, goal), "hff")(state).h


class _Clock:
    def __init__(self) -> None:
        self.cpu0 = time.process_time()
        self.wall0 = time.perf_counter()

    def cpu(self) -> float:
        return time.process_time() - self.cpu0

    def wall(self) -> float:
        return time.perf_counter() - self.wall0


@dataclass(frozen=True, slots=True)
class ReplanOptions:
    """The budgets and extensions of :func:`kernel_replan`.

    ``timeout_s`` bounds the patch search (all kernels tried together);
    ``scratch_timeout_s`` bounds the fallback, replanning from scratch
    (0: no fallback). ``lookahead`` and ``shortcut_window`` (0: off, the
    thesis) are the extensions described in the module's docstring;
    ``search`` is the built-in planner's search. ``race_share`` > 0 (with a
    scratch budget) races the kernel attempts against replanning from
    scratch, the kernels held to that share of scratch's CPU time after a
    head start of ``head_start_s`` CPU seconds (:mod:`flexrr.kernel.race`);
    ``timeout_s`` is then in the kernels' own CPU seconds. 0: the kernels
    first, then scratch (the thesis).
    """

    timeout_s: float = 10.0
    scratch_timeout_s: float = 60.0
    lookahead: int = 0
    shortcut_window: int = 0
    search: str = "gbfs"
    race_share: float = 0.0
    head_start_s: float = 0.5


#: The thesis' setting: 10 s for a patch to Kⁱ, 60 s from scratch, no lookahead, no shortcut.
THESIS = ReplanOptions()


def bounded(options: ReplanOptions) -> ReplanOptions:
    """``options`` as ``kernel+``: kernels Kⁱ … Kⁱ⁺⁵, the kernel shortcut, and a race against scratch.

    The race (10 % of scratch's CPU after a 0.5 s head start) is what bounds
    the price of a repair where every kernel is a dead end (§8.5 bench).
    """
    return replace(options, lookahead=5, shortcut_window=8, race_share=0.1, head_start_s=0.5)


def kernel_replan(
    task: Task,
    plan: Plan,
    step: int,
    state: State,
    kernels: KernelSet | None = None,
    options: ReplanOptions = THESIS,
) -> ReplanResult:
    """Repair ``plan`` at ``step`` from the observed ``state`` by kernel replanning (§8.4.3).

    ``kernels`` are those of ``plan`` (computed when not given); ``options``
    give the budgets and the extensions (:class:`ReplanOptions`).
    """
    if not 0 <= step <= len(plan):
        raise ValueError(f"step {step} is outside the plan (0..{len(plan)})")
    if options.lookahead < 0:
        raise ValueError("lookahead must be at least 0")
    if options.shortcut_window < 0:
        raise ValueError("shortcut_window must be at least 0")
    clock = _Clock()
    ks = compute_kernels(task, plan) if kernels is None else kernels
    if ks.plan is not plan and ks.plan != plan:
        raise ValueError("the kernels are not the kernels of this plan")
    if ks.goal is not task.goal and ks.goal != task.goal:
        raise ValueError(
            "kernel replanning repairs towards the task's goal: the kernels are for another goal"
        )
    suffix = plan[step:]
    if classify(ks, state, step) is Status.VALID and predict(task, suffix, state).status is Status.VALID:
        return ReplanResult(
            RepairStatus.ALREADY_VALID, suffix, (), step, (), clock.cpu(), clock.wall(), prepend(ks, (), step)
        )
    attempts: list[Attempt] = []
    repair = _Repair(task, plan, step, state, ks, options, clock)
    candidates = repair.candidates(attempts)
    racing = options.race_share > 0 and options.scratch_timeout_s > 0
    if candidates and racing:
        return _raced(repair, candidates, attempts)
    if candidates:
        patched = repair.patch(candidates, attempts, Deadline.after(options.timeout_s - clock.wall()))
        if patched is not None:
            return patched
    if options.scratch_timeout_s <= 0:
        return ReplanResult(
            RepairStatus.FAILED,
            (),
            (),
            None,
            tuple(attempts),
            clock.cpu(),
            clock.wall(),
            None,
            "no patch found and no budget for replanning from scratch",
        )
    fallback = replan_from_scratch(task, state, timeout_s=options.scratch_timeout_s, search=options.search)
    return _after_kernels(repair, attempts, fallback, bool(candidates))


def _after_kernels(
    repair: _Repair, attempts: list[Attempt], fallback: ReplanResult, tried: bool
) -> ReplanResult:
    """The result of replanning from scratch after the kernel attempts (``tried``: some kernel was searched)."""
    why = "no patch found" if tried else "no kernel reachable (relaxed)"
    return ReplanResult(
        fallback.status,
        fallback.plan,
        (),
        None,
        (*attempts, *fallback.attempts),
        repair.clock.cpu(),
        repair.clock.wall(),
        fallback.kernels,
        fallback.detail if fallback.status is RepairStatus.FAILED else f"{why}: replanned from scratch",
    )


def _raced(
    repair: _Repair, candidates: list[tuple[float, int, Goal]], attempts: list[Attempt]
) -> ReplanResult:
    """The kernel attempts raced against replanning from scratch (:mod:`flexrr.kernel.race`)."""
    options = repair.options
    mine: list[Attempt] = []
    outcome = race(
        lambda deadline: repair.patch(candidates, mine, deadline),
        lambda deadline: replan_from_scratch(
            repair.task, repair.state, timeout_s=deadline, search=options.search
        ),
        (options.timeout_s, options.scratch_timeout_s),
        options.race_share,
        options.head_start_s,
    )
    if outcome.kernel is not None:
        return replace(
            outcome.kernel, attempts=(*attempts, *outcome.kernel.attempts), cpu_s=repair.clock.cpu()
        )
    assert outcome.scratch is not None
    lost = [a if a.status != PlanStatus.TIMEOUT.value else replace(a, status="lost-race") for a in mine]
    return _after_kernels(repair, [*attempts, *lost], outcome.scratch, True)


@dataclass(frozen=True, slots=True)
class _Repair:
    """One kernel repair: the candidate kernels, then a patch to each in turn."""

    task: Task
    plan: Plan
    step: int
    state: State
    kernels: KernelSet
    options: ReplanOptions
    clock: _Clock

    def candidates(self, attempts: list[Attempt]) -> list[tuple[float, int, Goal]]:
        """Kernels K^step … K^(step+lookahead) with their estimates, most promising first.

        Never the goal itself (that is the fallback). All are first checked by
        one relaxed exploration (:func:`~flexrr.kernel.reach.relaxed_reachable`):
        a dead end is never searched nor estimated, and when every kernel is
        one the repair goes to scratch after that exploration alone.
        """
        n = len(self.plan)
        clock = self.clock
        last = min(n - 1, self.step + self.options.lookahead)
        goals: list[tuple[int, Goal]] = []
        for j in range(self.step, last + 1):
            kernel = self.kernels.kernels[j]
            if kernel.impossible is not None:
                attempts.append(Attempt(j, math.inf, "impossible", 0, 0.0, 0.0))
                continue
            goals.append((j, kernel_goal(self.task, kernel, self.state)))
        t_cpu, t_wall = clock.cpu(), clock.wall()
        reachable = relaxed_reachable(self.task, self.state, [g for _, g in goals])
        cost = (clock.cpu() - t_cpu, clock.wall() - t_wall)  # of the one exploration, on the first dead end
        candidates: list[tuple[float, int, Goal]] = []
        for (j, goal), ok in zip(goals, reachable, strict=True):
            if not ok:
                attempts.append(Attempt(j, math.inf, "dead-end", 0, *cost))
                cost = (0.0, 0.0)
                continue
            candidates.append((_estimate(self.task, goal, self.state) + (n - j), j, goal))
        candidates.sort(key=lambda c: (c[0], c[1]))
        return candidates

    def patch(
        self, candidates: list[tuple[float, int, Goal]], attempts: list[Attempt], deadline: Deadline
    ) -> ReplanResult | None:
        """The first patch found by ``deadline`` that passes the predictor's check (None: none)."""
        task, plan, state, clock = self.task, self.plan, self.state, self.clock
        for k, (estimate, j, goal) in enumerate(candidates):
            if deadline.left() <= 0:
                break
            budget = deadline if k == len(candidates) - 1 else deadline.share(0.5)
            t_cpu, t_wall = clock.cpu(), clock.wall()
            result = planner.plan(task, state, goal, search=self.options.search, timeout_s=budget)
            if result.status is not PlanStatus.SOLVED:
                attempts.append(
                    Attempt(j, estimate, result.status.value, 0, clock.cpu() - t_cpu, clock.wall() - t_wall)
                )
                continue
            repaired = result.plan + plan[j:]
            if predict(task, repaired, state).status is not Status.VALID:
                attempts.append(
                    Attempt(
                        j, estimate, "rejected", len(result.plan), clock.cpu() - t_cpu, clock.wall() - t_wall
                    )
                )
                continue
            attempts.append(
                Attempt(j, estimate, "solved", len(result.plan), clock.cpu() - t_cpu, clock.wall() - t_wall)
            )
            return self.patched(result.plan, j, attempts)
        return None

    def patched(self, patch: Plan, j: int, attempts: list[Attempt]) -> ReplanResult:
        """The result for ``patch`` to K^j followed by the old suffix, shortened when asked."""
        n = len(self.plan)
        repaired = patch + self.plan[j:]
        repaired_kernels = prepend(self.kernels, patch, j)
        detail = f"patch of {len(patch)} step(s) to K^{j}, then steps {j}..{n - 1} of the old plan"
        dropped: tuple[int, ...] = ()
        if self.options.shortcut_window > 0:
            repaired, repaired_kernels, dropped = _shortened(
                self.task, repaired, repaired_kernels, self.state, self.options.shortcut_window
            )
            if dropped:
                detail += f"; {len(dropped)} step(s) the kernels show unneeded dropped"
        return ReplanResult(
            RepairStatus.PATCHED,
            repaired,
            patch,
            j,
            tuple(attempts),
            self.clock.cpu(),
            self.clock.wall(),
            repaired_kernels,
            detail,
            dropped,
        )


def _shortened(
    task: Task, plan: Plan, kernels: KernelSet, state: State, window: int
) -> tuple[Plan, KernelSet, tuple[int, ...]]:
    """``plan`` (valid from ``state``) shortened by its kernels, if the shorter plan passes the predictor."""
    if not kernels.kernels[0].holds(state, task.tolerance):  # valid by the predictor, not by K⁰ (rounding)
        return plan, kernels, ()
    short = shortcut(kernels, state, window=window)
    if not short.dropped or predict(task, short.plan, state).status is not Status.VALID:
        return plan, kernels, ()
    return short.plan, short.kernels, short.dropped


def replan_from_scratch(
    task: Task, state: State, *, timeout_s: float | Deadline = 60.0, search: str = "gbfs"
) -> ReplanResult:
    """Plan from ``state`` to the task's goal, checked by the predictor: the baseline of §8.5."""
    clock = _Clock()
    result = planner.plan(task, state, task.goal, search=search, timeout_s=timeout_s)

    def failed(answer: str, length: int, detail: str) -> ReplanResult:
        attempt = Attempt(None, math.nan, answer, length, clock.cpu(), clock.wall())
        return ReplanResult(
            RepairStatus.FAILED, (), (), None, (attempt,), clock.cpu(), clock.wall(), None, detail
        )

    if result.status is not PlanStatus.SOLVED:
        return failed(result.status.value, 0, f"replanning from scratch: {result.status.value}")
    if predict(task, result.plan, state).status is not Status.VALID:
        return failed(
            "rejected",
            len(result.plan),
            "replanning from scratch: the plan found fails the predictor's check",
        )
    attempt = Attempt(None, math.nan, "solved", len(result.plan), clock.cpu(), clock.wall())
    return ReplanResult(
        RepairStatus.REPLANNED,
        result.plan,
        (),
        None,
        (attempt,),
        clock.cpu(),
        clock.wall(),
        compute_kernels(task, result.plan),
        f"new plan of {len(result.plan)} step(s)",
    )

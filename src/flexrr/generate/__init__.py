"""Problem generators (thesis App. B): seeded, deterministic (problem, plan) pairs on the shipped MMA domains.

::

    from flexrr.generate import generate, write, scaling_suite

    case = generate("rover", 12, seed=3)              # 12 sites, a plan of ~13 steps
    problem_path, plan_path = write(case, "out/")     # out/rover-n12-s3.pddl, .plan
    cases = scaling_suite("driverlog", smoke=True)    # a few cases of the §7.3 suite

Each generator builds its plan constructively (no planner), predicts what
the plan's own modalities consume from the action model, and sets the
numeric goals from that prediction and a *tightness* (see
:mod:`flexrr.generate._base` and each module's docstring), so that the plan
is, in most cases, **partially valid at step 0**: a DMAP of the plan's
length, which a modality reassignment solves in most but not all cases.

* :mod:`~flexrr.generate.rover` — ``size`` sites (App. B.1, §7.2 medium/hard, §7.3);
* :mod:`~flexrr.generate.driverlog` — ``size`` locations (App. B.2, §7.3);
* :mod:`~flexrr.generate.zenotravel` — ``size`` passengers (§7.2).

The same (domain, size, seed) always gives the same text, on every machine
and Python run; ``hard=True`` keeps the map, the objects and the plan of the
medium case and adds or tightens numeric goals. Suites:

* :func:`scaling_suite` — §7.3: Rover 405 cases (45 sizes × 9, plans of
  1–50 steps), DriverLog 225 cases (plans of 5–75 steps);
* :func:`competence_suite` — §7.2: ZenoTravel 81, DriverLog 60, Rover 45
  medium + 36 hard;
* :func:`extended_suite` — beyond the thesis: a few plans of about 100, 150
  and 200 steps per domain.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from flexrr.generate import driverlog, rover, zenotravel
from flexrr.generate._base import Generated

__all__ = [
    "COMPETENCE_GROUPS",
    "GENERATORS",
    "Generated",
    "SuiteGroup",
    "competence_suite",
    "extended_suite",
    "generate",
    "scaling_suite",
    "write",
]

Generator = Callable[..., Generated]

#: Domain name (the shipped domain's folder) -> its generator ``(size, seed, *, hard, tightness)``.
GENERATORS: dict[str, Generator] = {
    "driverlog": driverlog.generate,
    "rover": rover.generate,
    "zenotravel": zenotravel.generate,
}


def generate(
    domain: str, size: int, seed: int, *, hard: bool = False, tightness: float | None = None
) -> Generated:
    """A problem of ``domain`` of the given size and its plan; the same arguments give the same text.

    ``size`` is the number of sites (rover), locations (driverlog) or
    passengers (zenotravel). ``tightness`` fixes the strictness of every
    numeric goal instead of drawing it per goal: a fraction of the way from
    the plan's predicted value to a better reference value (the plan without
    its final ``comm`` for the rover; a valid modality reassignment — the
    witness — otherwise); ``0 < tightness < 1`` makes the plan partially valid
    while the reference meets the goal, ``tightness <= 0`` makes the plan valid.
    """
    try:
        generator = GENERATORS[domain]
    except KeyError:
        raise ValueError(
            f"no generator for domain '{domain}' (known: {', '.join(sorted(GENERATORS))})"
        ) from None
    return generator(size, seed, hard=hard, tightness=tightness)


def write(generated: Generated, directory: str | Path) -> tuple[Path, Path]:
    """Write ``NAME.pddl`` and ``NAME.plan`` into ``directory`` (created if needed); return their paths."""
    folder = Path(directory)
    folder.mkdir(parents=True, exist_ok=True)
    problem_path = folder / f"{generated.name}.pddl"
    plan_path = folder / f"{generated.name}.plan"
    problem_path.write_text(generated.problem_text, encoding="utf-8")
    plan_path.write_text(generated.plan_text, encoding="utf-8")
    return problem_path, plan_path


def _cases(
    domain: str, sizes: Iterable[int], per_size: int, *, max_length: int | None = None, hard: bool = False
) -> list[Generated]:
    """For each size, the first ``per_size`` seeds 0, 1, 2, ... whose plan has at most ``max_length`` steps."""
    out: list[Generated] = []
    for size in sizes:
        found = 0
        seed = 0
        while found < per_size:
            case = generate(domain, size, seed, hard=hard)
            seed += 1
            if max_length is not None and case.plan_length > max_length:
                if seed > 50 * per_size:
                    raise ValueError(f"{domain} size {size}: too few plans of at most {max_length} steps")
                continue
            out.append(case)
            found += 1
    return out


def _smoke(cases: list[Generated], count: int = 20) -> list[Generated]:
    """About ``count`` cases spread evenly over the suite (which is ordered by size)."""
    if len(cases) <= count:
        return cases
    step = len(cases) / count
    return [cases[int(k * step + step / 2)] for k in range(count)]


def scaling_suite(domain: str, *, smoke: bool = False) -> list[Generated]:
    """The §7.3 scaling benchmark (FLEX-R): DMAPs from step 0 of growing plans.

    * ``rover``: 405 cases, sizes (sites) 1–45 with 9 seeds each — for each
      size the first 9 seeds whose plan has at most 50 steps — so the plans
      span 1–50 steps as in the thesis;
    * ``driverlog``: 225 cases, sizes (locations) 2–16 with 15 seeds each,
      plans of at most 75 steps. (The shipped domain loads and unloads only
      a truck without its driver, so every stop costs a disembark and a
      board: App. B.2's ⌊N/2⌋ packages make ~4·N-step plans, and 75 steps
      are reached at N ≈ 16, not 30; see the module's docstring.)

    ``smoke=True`` gives about 20 cases spread over the sizes.
    """
    if domain == "rover":
        cases = _cases("rover", rover.SCALING_SIZES, rover.SCALING_SEEDS, max_length=50)
    elif domain == "driverlog":
        cases = _cases("driverlog", driverlog.SCALING_SIZES, driverlog.SCALING_SEEDS, max_length=75)
    else:
        raise ValueError(f"§7.3 has no scaling suite for '{domain}' (rover, driverlog)")
    return _smoke(cases) if smoke else cases


@dataclass(frozen=True, slots=True)
class SuiteGroup:
    """Part of a §7.2 test set: ``per_size`` cases for each size, plans of ``min_length``–``max_length`` steps."""

    variant: str  # "" or the thesis' subset name ("medium", "hard")
    hard: bool
    sizes: tuple[int, ...]
    per_size: int
    min_length: int = 1
    max_length: int | None = None

    def cases(
        self,
        domain: str,
        size: int,
        count: int,
        accept: Callable[[Generated], Generated | None] | None = None,
    ) -> list[Generated]:
        """The first ``count`` seeds 0, 1, 2, ... of ``size`` whose plan fits and that ``accept`` keeps (and maps)."""
        out: list[Generated] = []
        seed = 0
        while len(out) < count:
            if seed > 100 * count:
                raise ValueError(f"{domain} size {size}: too few cases within {seed} seeds")
            case = generate(domain, size, seed, hard=self.hard)
            seed += 1
            if case.plan_length < self.min_length or (
                self.max_length is not None and case.plan_length > self.max_length
            ):
                continue
            kept = case if accept is None else accept(case)
            if kept is not None:
                out.append(kept)
        return out


#: The §7.2 test sets: ZenoTravel 81, DriverLog 60 (plans of at most 64 steps), Rover 45 medium + 36 hard
#: (plans of 15–20 steps).
COMPETENCE_GROUPS: dict[str, tuple[SuiteGroup, ...]] = {
    "zenotravel": (SuiteGroup("", False, zenotravel.COMPETENCE_SIZES, 9),),
    "driverlog": (SuiteGroup("", False, tuple(range(5, 15)), 6, max_length=64),),
    "rover": (
        SuiteGroup("medium", False, tuple(range(14, 19)), 9, 15, 20),
        SuiteGroup("hard", True, tuple(range(15, 19)), 9, 15, 20),
    ),
}


def competence_suite(
    domain: str, *, smoke: bool = False, accept: Callable[[Generated], Generated | None] | None = None
) -> list[Generated]:
    """The §7.2 test sets (FLEX-RR vs FLEX-REPLAN), with the thesis' counts and plan lengths.

    * ``zenotravel``: 81 cases, 4–12 passengers × 9 seeds (plans of ~12–40 steps);
    * ``driverlog``: 60 cases, 5–14 locations × 6 seeds (plans of 14–60 steps, at most 64);
    * ``rover``: 45 medium cases (sizes 14–18 × 9) and 36 hard ones (15–18 × 9),
      plans of 15–20 steps.

    For each size the first seeds whose plan fits are taken — of those that
    ``accept`` keeps, when given (it returns the case to use, or ``None``).
    """
    if domain not in COMPETENCE_GROUPS:
        raise ValueError(f"§7.2 has no test set for '{domain}' (zenotravel, driverlog, rover)")
    cases = [
        case
        for group in COMPETENCE_GROUPS[domain]
        for size in group.sizes
        for case in group.cases(domain, size, group.per_size, accept)
    ]
    return _smoke(cases) if smoke else cases


def extended_suite(domain: str, *, per_size: int = 3) -> list[Generated]:
    """Beyond the thesis: ``per_size`` cases with plans of about 100, 150 and 200 steps."""
    sizes = {
        "rover": rover.EXTENDED_SIZES,
        "driverlog": driverlog.EXTENDED_SIZES,
        "zenotravel": zenotravel.EXTENDED_SIZES,
    }
    if domain not in sizes:
        raise ValueError(f"no generator for domain '{domain}' (known: {', '.join(sorted(sizes))})")
    return _cases(domain, sizes[domain], per_size)

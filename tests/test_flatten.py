"""Flattening and compacting (Fig. 3.2): exact round trips and plans that stay valid."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from conftest import BENCHMARKS, run_cli
from flexrr import benchmarks as shipped_benchmarks
from flexrr import domains
from flexrr.lang.flatten import compact, flat_name, flatten
from flexrr.lang.load import domain_from_text, load_domain, load_problem
from flexrr.lang.planfile import PlanLine, read_plan_file
from flexrr.lang.write import write_mma_domain, write_pddl_domain
from flexrr.simulate.predict import Status, predict
from flexrr.task.ground import ground
from flexrr.task.plan import bind_plan

SHIPPED = domains.shipped()


def test_three_shipped_domains() -> None:
    assert SHIPPED == ["driverlog", "rover", "rover-acts", "zenotravel"]


@pytest.mark.parametrize("name", SHIPPED)
def test_flatten_compact_flatten_is_the_identity(name: str) -> None:
    domain = load_domain(domains.resolve_domain(name))
    flat, _ = flatten(domain)
    text = write_pddl_domain(flat)
    again, _ = flatten(compact(flat))
    assert write_pddl_domain(again) == text
    # and compacting gives back the MMA domain itself
    assert write_mma_domain(compact(flat)) == write_mma_domain(domain)
    # the written forms parse back to the same model (plain PDDL keeps over-all conditions as comments only)
    if not any(a.over_all for a in flat.actions):
        assert domain_from_text(text, "flat.pddl") == flat
    assert domain_from_text(write_mma_domain(domain), "mma.pddl") == domain


@pytest.mark.parametrize("name", SHIPPED)
def test_flattened_actions_are_one_per_modality(name: str) -> None:
    domain = load_domain(domains.resolve_domain(name))
    flat, fmap = flatten(domain)
    assert len(flat.actions) == sum(len(a.modalities) for a in domain.actions)
    assert all(a.is_plain for a in flat.actions)
    for a in domain.actions:
        for mod in a.modalities:
            assert fmap.lookup(flat_name(a, mod.name)) == (a.name, mod.name)


def test_compacting_ipc_zenotravel_gives_fly_with_two_modalities() -> None:
    domain = load_domain(shipped_benchmarks.zenotravel_numeric() / "domain.pddl")
    mma = compact(domain)
    names = [a.name for a in mma.actions]
    assert names == ["board", "debark", "fly", "refuel"]
    fly = mma.action("fly")
    assert fly is not None and [m.name for m in fly.modalities] == ["fly", "zoom"]
    refuel = mma.action("refuel")
    assert refuel is not None and refuel.is_plain
    # compact ∘ flatten ∘ compact = compact, and flatten names fly/zoom back
    flat, _ = flatten(mma)
    assert [a.name for a in flat.actions] == ["board", "debark", "fly", "fly_zoom", "refuel"]
    assert write_mma_domain(compact(flat)) == write_mma_domain(mma)


def _plan_on(domain_model, problem_path: Path, lines: list[PlanLine]) -> Status:  # type: ignore[no-untyped-def]
    task = ground(domain_model, load_problem(problem_path, domain_model))
    return predict(task, bind_plan(task, lines)).status


ZENO = BENCHMARKS / "trajectories" / "zenotravel"


@pytest.mark.parametrize(
    "problem", sorted(ZENO.glob("pfile*.pddl"))[:6] if ZENO.is_dir() else [], ids=lambda p: p.stem
)
def test_a_valid_plan_stays_valid_on_the_compacted_and_flattened_forms(problem: Path) -> None:
    domain = load_domain(ZENO / "domain.pddl")
    lines = read_plan_file(problem.with_suffix(".solution"))
    assert _plan_on(domain, problem, lines) is Status.VALID
    mma = compact(domain)
    as_mma = [replace(ln, name="fly", modality=ln.name) if ln.name in ("fly", "zoom") else ln for ln in lines]
    assert _plan_on(mma, problem, as_mma) is Status.VALID
    flat, _ = flatten(mma)
    as_flat = [replace(ln, name="fly_zoom") if ln.name == "zoom" else ln for ln in lines]
    assert _plan_on(flat, problem, as_flat) is Status.VALID


@pytest.mark.parametrize(
    "name,problem,plan",
    [("rover", "fig6-2", "fig6-2"), ("zenotravel", "fig6-7", "fig6-7"), ("driverlog", "example", "example")],
)
def test_a_shipped_plan_stays_valid_on_the_flattened_domain(
    name: str, problem: str, plan: str, tmp_path: Path
) -> None:
    domain_path = domains.resolve_domain(name)
    flat_path = tmp_path / "flat.pddl"
    code, _, err = run_cli("flatten", name, "-o", str(flat_path))
    assert code == 0, err
    lines = read_plan_file(domains.resolve_in(domain_path, plan, "plan"))
    mma = load_domain(domain_path)
    problem_path = Path(domains.resolve_in(domain_path, problem, "problem"))
    assert _plan_on(mma, problem_path, lines) is Status.VALID
    flat = load_domain(flat_path)
    as_flat = []
    for ln in lines:
        action = mma.action(ln.name)
        assert action is not None
        as_flat.append(
            replace(ln, name=flat_name(action, ln.modality or action.modalities[0].name), modality=None)
        )
    assert _plan_on(flat, problem_path, as_flat) is Status.VALID


def test_cli_compact_and_flatten_write_files(tmp_path: Path) -> None:
    out = tmp_path / "zeno-mma.pddl"
    code, _, err = run_cli(
        "compact", str(shipped_benchmarks.zenotravel_numeric() / "domain.pddl"), "-o", str(out)
    )
    assert code == 0, err
    assert ":modalities" in out.read_text()
    mapping = tmp_path / "map.json"
    code, stdout, _ = run_cli("flatten", str(out), "--map", str(mapping))
    assert code == 0 and "(:action fly_zoom" in stdout
    assert '"fly_zoom"' in mapping.read_text()

"""MMA plans bound to a task: each step a ground action and one of its modalities."""

from __future__ import annotations

from dataclasses import dataclass

from flexrr.errors import InputError
from flexrr.lang.flatten import FlatteningMap, flattening_map
from flexrr.lang.model import DEFAULT_MODALITY, Action, Domain
from flexrr.lang.planfile import PlanLine
from flexrr.task.ground import ground_name, ground_step
from flexrr.task.task import GroundAction, GroundModality, Task


@dataclass(frozen=True, slots=True)
class Step:
    """``action`` performed in ``modality``."""

    action: GroundAction
    modality: GroundModality

    def text(self) -> str:
        if len(self.action.modalities) == 1 and self.modality.name == DEFAULT_MODALITY:
            return self.action.name
        return f"{self.action.name} @{self.modality.name}"


Plan = tuple[Step, ...]


def plan_text(plan: Plan) -> str:
    """The plan in the plan-file format, one step per line."""
    return "".join(step.text() + "\n" for step in plan)


def ipc_step(step: Step) -> str:
    """One step in the IPC/VAL form: ``(drive_cruise r1 a b)``, the name ``flexrr flatten`` gives it, no ``@``."""
    action, modality = step.action, step.modality.name
    plain = len(action.modalities) == 1 and modality == DEFAULT_MODALITY
    name = action.schema if plain or modality == action.schema else f"{action.schema}_{modality}"
    return f"({' '.join((name, *action.args))})"


def ipc_plan_text(plan: Plan) -> str:
    """The plan in the IPC/VAL form that VAL, Unified Planning and other planners read (flattened names)."""
    return "".join(ipc_step(step) + "\n" for step in plan)


def with_modality(step: Step, name: str) -> Step:
    """The same action in another modality."""
    mod = step.action.modality(name)
    if mod is None:
        raise ValueError(f"{step.action.name} has no modality {name}")
    return Step(step.action, mod)


def bind_plan(task: Task, lines: list[PlanLine], path: str = "<plan>") -> Plan:
    """Resolve plan lines to ground steps of ``task``.

    A step names an MMA (then ``@modality`` is needed unless it has only one)
    or a flattened action (``drive_cruise``, whose modality is implied). A step
    that reads a static fluent the problem leaves undefined is bad input.
    """
    domain = task.domain
    fmap = flattening_map(domain)
    objects = {**dict(domain.constants), **dict(task.problem.objects)}
    steps: list[Step] = []
    for line in lines:
        schema, implied = _schema_of(domain, fmap, line, path)
        _check_arguments(domain, objects, schema, line, path)
        mod_name = _modality_name(schema, implied, line, path)
        action = task.action_index.get(ground_name(schema.name, line.args))
        modality = action.modality(mod_name) if action is not None else None
        if action is None or modality is None:
            action = ground_step(task, schema, line.args)
            modality = action.modality(mod_name)
            assert modality is not None
        for reason in () if action.blocked else modality.blocked:  # an impossible step is just invalid
            if "undefined" in reason:
                raise InputError(
                    path,
                    line.pos.line,
                    line.pos.column,
                    f"step {len(steps)} {line.text()} {reason} in {task.problem.path}",
                )
        steps.append(Step(action, modality))
    return tuple(steps)


def _schema_of(domain: Domain, fmap: FlatteningMap, line: PlanLine, path: str) -> tuple[Action, str | None]:
    """The MMA a plan line names, and the modality a flattened name implies (None: not flattened)."""
    schema = domain.action(line.name)
    if schema is not None:
        return schema, None
    found = fmap.lookup(line.name)
    if found is None:
        at = line.name_pos or line.pos
        raise InputError(path, at.line, at.column, f"unknown action '{line.name}'")
    schema = domain.action(found[0])
    assert schema is not None
    return schema, found[1]


def _check_arguments(
    domain: Domain, objects: dict[str, str], schema: Action, line: PlanLine, path: str
) -> None:
    """As many arguments as parameters, each a known object of a fitting type."""
    if len(line.args) != len(schema.parameters):
        raise InputError(
            path,
            line.pos.line,
            line.pos.column,
            f"action '{schema.name}' takes {len(schema.parameters)} argument(s), got {len(line.args)}",
        )
    for k, (arg, param) in enumerate(zip(line.args, schema.parameters, strict=True)):
        at = line.arg_position(k)
        if arg not in objects:
            raise InputError(path, at.line, at.column, f"unknown object '{arg}' in {line.text()}")
        if not any(domain.is_subtype(objects[arg], t) for t in param.types):
            raise InputError(
                path,
                at.line,
                at.column,
                f"object '{arg}' has type {objects[arg]}, but {param.name} of "
                f"'{schema.name}' needs {' or '.join(param.types)}",
            )


def _modality_name(schema: Action, implied: str | None, line: PlanLine, path: str) -> str:
    """The modality a plan line runs: written, implied by a flattened name, or the only one."""
    mod_name = line.modality
    if implied is not None:
        if mod_name is not None and mod_name != implied:
            pos = line.modality_pos or line.pos
            raise InputError(
                path,
                pos.line,
                pos.column,
                f"'{line.name}' is modality '{implied}' of '{schema.name}', not '{mod_name}'",
            )
        mod_name = implied
    elif mod_name is None:
        if len(schema.modalities) > 1:
            names = ", ".join(m.name for m in schema.modalities)
            raise InputError(
                path,
                line.pos.line,
                line.pos.column,
                f"step {line.text()} needs a modality: '{schema.name}' has {names} "
                f"(write '@{schema.modalities[0].name}')",
            )
        mod_name = schema.modalities[0].name
    if schema.modality(mod_name) is None:
        pos = line.modality_pos or line.pos
        names = ", ".join(m.name for m in schema.modalities)
        raise InputError(
            path,
            pos.line,
            pos.column,
            f"unknown modality '{mod_name}' of '{schema.name}' (it has: {names})",
        )
    return mod_name

"""Noise on the numeric effects of executed actions (§7.1): seeded, per fluent or per action.

A noise specification is a comma-separated list of ``TARGET:DIST:LEVEL``
rules, e.g. ``power:gauss:0.15,time:uniform:0.1`` or
``drive/power:gauss:0.3``. TARGET is a function name (every ground fluent of
it), a ground fluent ``(power r1)``, or ``ACTION/…`` to restrict the rule to
one action schema. DIST is ``gauss`` (ε ~ N(0, LEVEL)) or ``uniform``
(ε ~ U(−LEVEL, LEVEL)); with ``+`` appended (``gauss+``, ``uniform+``) ε is
taken as |ε|, an overconsumption only. The change a step makes to the fluent
is multiplied by (1 + ε). The first matching rule applies.
"""

from __future__ import annotations

import random
import re
from dataclasses import dataclass

from flexrr.errors import UsageError, shorten
from flexrr.task.task import Task

_RULE = re.compile(
    r"^\s*(?:(?P<action>[a-z][a-z0-9_\-]*)/)?(?P<target>\([^()]*\)|[a-z][a-z0-9_\-]*)\s*:\s*"
    r"(?P<dist>gauss|gaussian|uniform)(?P<plus>\+?)\s*:\s*(?P<level>[0-9]*\.?[0-9]+(?:e-?[0-9]+)?)\s*$"
)


#: The largest noise level: ε is relative to the change a step makes, 10 is 1000 %.
MAX_LEVEL = 10.0


@dataclass(frozen=True, slots=True)
class NoiseRule:
    action: str | None
    target: str  # function name, or ground fluent "(f a b)"
    dist: str  # "gauss" | "uniform"
    level: float
    positive: bool = False

    def matches(self, schema: str, fluent: str) -> bool:
        if self.action is not None and self.action != schema:
            return False
        if self.target.startswith("("):
            return self.target == fluent
        return fluent[1:].split(" ", 1)[0].rstrip(")") == self.target


@dataclass(frozen=True, slots=True)
class NoiseModel:
    rules: tuple[NoiseRule, ...] = ()

    def factor(self, rng: random.Random, schema: str, fluent: str) -> float:
        """1 + ε for this (action, fluent), drawing ε from ``rng``; 1 when no rule matches."""
        for rule in self.rules:
            if rule.matches(schema, fluent):
                eps = (
                    rng.gauss(0.0, rule.level)
                    if rule.dist == "gauss"
                    else rng.uniform(-rule.level, rule.level)
                )
                return 1.0 + (abs(eps) if rule.positive else eps)
        return 1.0


def parse_noise(spec: str | None) -> NoiseModel:
    """Parse a ``--noise`` specification; empty or None is no noise."""
    if not spec or not spec.strip():
        return NoiseModel()
    rules = []
    for part in spec.lower().split(","):
        match = _RULE.match(part)
        if match is None:
            raise UsageError(
                f"--noise: cannot read '{shorten(part.strip())}' (expected TARGET:gauss|uniform:LEVEL, "
                "e.g. power:gauss:0.15 or drive/(power r1):uniform+:0.2)"
            )
        target = re.sub(r"\s+", " ", match["target"].strip()).replace("( ", "(").replace(" )", ")")
        dist = "gauss" if match["dist"].startswith("gauss") else "uniform"
        if not float(match["level"]) <= MAX_LEVEL:
            raise UsageError(
                f"--noise: level {shorten(match['level'])} is out of range (0 to {MAX_LEVEL:g}, "
                "a relative error: 0.1 is 10 %)"
            )
        rules.append(NoiseRule(match["action"], target, dist, float(match["level"]), bool(match["plus"])))
    return NoiseModel(tuple(rules))


def check_noise(noise: NoiseModel, task: Task) -> None:
    """Refuse a rule that names no action schema, or no fluent an action of ``task`` changes.

    A rule that matches nothing would leave the run silently noise-free.
    """
    schemas = {a.name for a in task.domain.actions}
    changed = set(task.fluents)
    functions = {name[1:].split(" ", 1)[0].rstrip(")") for name in changed}
    for rule in noise.rules:
        spec = f"{rule.action + '/' if rule.action else ''}{rule.target}"
        if rule.action is not None and rule.action not in schemas:
            raise UsageError(
                f"--noise {shorten(spec)}: no action '{shorten(rule.action)}' in the domain "
                f"(actions: {', '.join(sorted(schemas))})"
            )
        if rule.target.startswith("("):
            if rule.target not in changed:
                raise UsageError(
                    f"--noise {shorten(spec)}: {shorten(rule.target)} is not a fluent the plan's actions can change"
                )
        elif rule.target not in functions:
            raise UsageError(
                f"--noise {shorten(spec)}: no function '{shorten(rule.target)}' that an action changes "
                f"(functions: {', '.join(sorted(functions))})"
            )

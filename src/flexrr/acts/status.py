"""The Status Estimator of ActS (Fig. 9.5, §9.4.1): raw samples to a status with derivatives and abstractions.

Each sample (:class:`flexrr.supervise.environment.Sample`: a time in seconds
and fluents by name) gives the value of every status variable of the
knowledge base (``pitch``, ``roll`` in degrees). The estimator adds

* the derivative of each variable, per second: the sample's own
  ``<name>-derivative`` fluent when the platform measures it (a gyro), else
  the finite difference with the previous sample (0 on the first);
* the qualitative abstractions the rules use, ``attitude(x, [t-Δ, t])``: the
  worst quality (nominal < border < non-nominal) of x over the samples of the
  last Δ seconds, the current one included.

The history H keeps just the samples the longest window needs.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from flexrr.acts.knowledge import QUALITIES, KnowledgeBase, Quality
from flexrr.errors import FlexrrError
from flexrr.supervise.environment import Sample

DERIVATIVE_SUFFIX = "-derivative"


class SampleError(FlexrrError):
    """A status sample that lacks a status variable or carries a value that is not a finite number."""


@dataclass(frozen=True, slots=True)
class Status:
    """The rover's snapshot status_t: values, derivatives and abstractions, indexed as in the knowledge base.

    ``qualities[k]`` is abstraction ``k`` of :attr:`KnowledgeBase.abstractions`.
    """

    time: float
    variables: tuple[str, ...]
    values: tuple[float, ...]
    derivatives: tuple[float, ...]
    qualities: tuple[Quality, ...] = ()

    def value(self, name: str) -> float:
        return self.values[self.variables.index(name)]

    def derivative(self, name: str) -> float:
        return self.derivatives[self.variables.index(name)]

    def fluent(self, name: str) -> float:
        """A status fluent by the domain's name: ``roll`` is the value, ``roll-derivative`` its derivative."""
        if name.endswith(DERIVATIVE_SUFFIX) and name[: -len(DERIVATIVE_SUFFIX)] in self.variables:
            return self.derivative(name[: -len(DERIVATIVE_SUFFIX)])
        return self.value(name)

    def fluents(self) -> dict[str, float]:
        """Every status fluent by name (values and ``-derivative``\\ s), for the log and FLEX-RR."""
        out = dict(zip(self.variables, self.values, strict=True))
        out.update({v + DERIVATIVE_SUFFIX: d for v, d in zip(self.variables, self.derivatives, strict=True)})
        return out


class StatusEstimator:
    """Turns the stream of samples of one running action into statuses (``interpret_raw_data`` of Alg. 11)."""

    def __init__(self, kb: KnowledgeBase) -> None:
        self.kb = kb
        self.names = tuple(v.name for v in kb.variables)
        self.derivative_keys = tuple(n + DERIVATIVE_SUFFIX for n in self.names)
        self.span = kb.history_span
        self.abstractions = tuple((a.variable, a.delta) for a in kb.abstractions)
        self.severity = tuple(v.severity for v in kb.variables)
        self.history: deque[tuple[float, tuple[int, ...]]] = deque()
        self.last: tuple[float, tuple[float, ...]] | None = None

    def reset(self) -> None:
        """Forget the history (a new action starts)."""
        self.history.clear()
        self.last = None

    def observe(self, sample: Sample) -> Status:
        """The status at ``sample.time``; H is appended and trimmed to the longest window."""
        t = sample.time
        if not math.isfinite(t):
            raise SampleError(f"sample time {t} is not a finite number")
        fluents = sample.fluents
        values = tuple(_finite(fluents, name, t) for name in self.names)
        derivatives = self._derivatives(t, values, fluents)
        self.last = (t, values)
        codes = tuple(s(x) for s, x in zip(self.severity, values, strict=True))
        history = self.history
        history.append((t, codes))
        while history and history[0][0] < t - self.span:
            history.popleft()
        qualities = tuple(self._worst(t, v, delta) for v, delta in self.abstractions)
        return Status(t, self.names, values, derivatives, qualities)

    def _derivatives(
        self, t: float, values: tuple[float, ...], fluents: dict[str, float]
    ) -> tuple[float, ...]:
        last = self.last
        out = []
        for k, key in enumerate(self.derivative_keys):
            if key in fluents:
                out.append(_finite(fluents, key, t))
            elif last is None:
                out.append(0.0)
            else:
                dt = t - last[0]
                if not dt > 0:
                    raise SampleError(f"sample at t={t} does not come after the previous one (t={last[0]})")
                out.append((values[k] - last[1][k]) / dt)
        return tuple(out)

    def _worst(self, t: float, variable: int, delta: float) -> Quality:
        worst = 0
        start = t - delta
        for when, codes in reversed(self.history):
            if when < start:
                break
            if codes[variable] > worst:
                worst = codes[variable]
        return QUALITIES[worst]


def _finite(fluents: dict[str, float], name: str, t: float) -> float:
    try:
        x = float(fluents[name])
    except KeyError:
        raise SampleError(f"sample at t={t} has no {name}") from None
    if not math.isfinite(x):
        raise SampleError(f"sample at t={t}: {name} = {x} is not a finite number")
    return x

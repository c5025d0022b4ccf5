"""Read the ``.trajectory`` files of numeric-sam (the reference traces in ../shared/benchmarks).

A trajectory is ``((:init ...)`` then, per step, ``(operator: (a ...))`` and
``(:state ...)``; each state lists ``(= (f args) value)`` and atoms.
"""

from __future__ import annotations

import re
from pathlib import Path

from flexrr.task.stateio import normalise_term

_STATE = re.compile(r"\((?::init|:state)(.*?)\)\s*$", re.MULTILINE)
_VALUE = re.compile(r"\(=\s*(\([^()]*\))\s*([-+0-9.eE]+)\)")
_ATOM = re.compile(r"\([^()]*\)")


def read_trajectory(path: Path) -> list[tuple[set[str], dict[str, float]]]:
    states = []
    for match in _STATE.finditer(path.read_text()):
        body = match.group(1)
        fluents = {}
        for fm in _VALUE.finditer(body):
            name = normalise_term(fm.group(1))
            assert name is not None
            fluents[name] = float(fm.group(2))
        atoms = set()
        for am in _ATOM.finditer(_VALUE.sub("", body)):
            name = normalise_term(am.group(0))
            assert name is not None
            atoms.add(name)
        states.append((atoms, fluents))
    return states

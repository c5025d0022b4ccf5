"""What a campaign's summary is: titled tables of named cells (``flexrr bench`` prints them, ``--json`` dumps them).

A :class:`Summary` is made from rows by :func:`flexrr.experiment.campaign.summarize`
(and :func:`flexrr.experiment.acts.acts_summary`); a table's rows are display
cells, keyed by the table's column keys, made JSON only by :meth:`Summary.as_json`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

#: A cell of a summary table: a figure, a count, a verdict, a label, or a small breakdown (outcome → count).
Cell = str | int | float | bool | None | Mapping[str, int] | Mapping[str, float | None]
TableRow = Mapping[str, Cell]


@dataclass(frozen=True, slots=True)
class SummaryTable:
    """One table: its title, its columns (key, label), its rows (key → cell; a missing key is an empty cell)."""

    title: str
    columns: tuple[tuple[str, str], ...]
    rows: tuple[TableRow, ...]

    def as_json(self) -> dict[str, object]:
        return {
            "title": self.title,
            "columns": [list(c) for c in self.columns],
            "rows": [{k: dict(v) if isinstance(v, Mapping) else v for k, v in r.items()} for r in self.rows],
        }


@dataclass(frozen=True, slots=True)
class Summary:
    """A campaign's figures as tables."""

    campaign: str
    tables: tuple[SummaryTable, ...] = ()

    def as_json(self) -> dict[str, object]:
        return {"campaign": self.campaign, "tables": [t.as_json() for t in self.tables]}

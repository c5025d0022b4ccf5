"""Figures and report of the experiments: the thesis' Ch. 7 and §8.5, from a results database.

::

    from flexrr.figures import render
    result = render("results.sqlite", "figures/")   # fig7-2.png … fig8-4.png, table7-1.png, index.html

Modules: :mod:`~flexrr.figures.thesis` (the thesis' stated values, with
sources), :mod:`~flexrr.figures.query` (reading the database),
:mod:`~flexrr.figures.summary` (what is plotted, and the metrics),
:mod:`~flexrr.figures.compare` (ours beside the thesis'),
:mod:`~flexrr.figures.plots` (one PNG per figure),
:mod:`~flexrr.figures.report` (``index.html``) and
:mod:`~flexrr.figures.render` (all of it).
"""

from __future__ import annotations

from flexrr.figures.query import ResultsError
from flexrr.figures.render import Result, render

__all__ = ["Result", "ResultsError", "render"]

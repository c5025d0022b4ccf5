"""Numbers as a report prints them: rounded to be read, never so far that a shortfall disappears.

:func:`number` rounds to four significant figures (no exponent for ordinary
magnitudes). :func:`against` prints a value and its bound with as many
decimals as it takes for the printed pair to compare as the exact pair does:
1156.2 against a bound of 1156.36 prints as ``1156.2`` and ``1156.4``, never
as ``1156`` and ``1156``.
"""

from __future__ import annotations

import math

#: Significant figures of an ordinary number in a report.
FIGURES = 4
#: The most decimals :func:`against` goes to.
MAX_DECIMALS = 12


def decimals(value: float, figures: int = FIGURES) -> int:
    """Decimals that show ``figures`` significant figures of ``value`` (0 for large values)."""
    if value == 0 or not math.isfinite(value):
        return 0
    return max(0, figures - 1 - math.floor(math.log10(abs(value))))


def fixed(value: float, places: int) -> str:
    """``value`` with ``places`` decimals, trailing zeros and a negative zero removed."""
    text = f"{value:.{places}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def number(value: float | None, figures: int = FIGURES) -> str:
    """A value for reading: ``–`` when undefined, ``inf``/``nan`` as such, else ``figures`` significant figures."""
    if value is None:
        return "–"
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if value != 0 and abs(value) < 10.0 ** -(MAX_DECIMALS - figures):
        return f"{value:.{figures - 1}e}"
    return fixed(value, decimals(value, figures))


def _sign(a: float, b: float) -> int:
    return (a > b) - (a < b)


def against(value: float, bound: float, figures: int = FIGURES) -> tuple[str, str]:
    """``value`` and ``bound`` printed so that the printed numbers order as the exact ones do.

    Starts at the decimals :func:`number` would use for either and adds one
    until the rounded pair compares like the exact pair (equal only when
    they are equal to :data:`MAX_DECIMALS` decimals).
    """
    if not (math.isfinite(value) and math.isfinite(bound)):
        return number(value, figures), number(bound, figures)
    places = max(decimals(value, figures), decimals(bound, figures))
    want = _sign(value, bound)
    while places < MAX_DECIMALS:
        a, b = fixed(value, places), fixed(bound, places)
        if _sign(float(a), float(b)) == want:
            return a, b
        places += 1
    return fixed(value, MAX_DECIMALS), fixed(bound, MAX_DECIMALS)

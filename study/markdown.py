"""Markdown of the report's tables: cells, rows, the header of a table and fractions in per cent."""
from __future__ import annotations

import math


def cell(text):
    """Markdown table cell: pipes in the text (``|u|``, ``||D||``) escaped."""
    return str(text).replace("|", "\\|")


def row(*cells):
    """One table row of the given cells (as they are: escape text with :func:`cell`)."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def header(*columns):
    """The header line and the rule line of a table with these columns."""
    return [row(*columns), "|" + "---|" * len(columns)]


def percent(fraction, digits=1, signed=True):
    """A fraction in per cent, ``+1.2 %`` (``1.2 %`` unsigned); ``n/a`` for None or a value that is not finite."""
    if fraction is None or not math.isfinite(fraction):
        return "n/a"
    return f"{100 * fraction:{'+' if signed else ''}.{digits}f} %"

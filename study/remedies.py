"""The remedies a run applied, from the registry :data:`solver.fields.RUN_EVENTS`: which entries are remedy counts.

Every entry of RUN_EVENTS is a remedy count (one column of the hard-case
table, one item of a run's summary line, in the registry's order) unless
:data:`PLACES` names it: a remedy added to the registry appears in the
tables without a change here.
"""
from __future__ import annotations

from solver.fields import RUN_EVENTS

#: The entries of RUN_EVENTS that are not remedy counts, by name: an amount (an area, m2 per unit width) goes
#: in brackets after the count it measures; None: not a remedy (shown with the remedies nowhere).
PLACES = {"fold_cut_area": "fold_cuts", "landing_area": "landings", "area_given_back": None,
          "remesh_surface_change": None, "restarts": None}
#: The remedy counts, in the registry's order.
REMEDIES = tuple(name for name in RUN_EVENTS if name not in PLACES)
#: count -> the amount that measures it
AMOUNTS = {count: amount for amount, count in PLACES.items() if count is not None}


def label(name):
    """The words of a remedy in a table or a summary (``split_moves``: ``split moves``)."""
    return name.replace("_", " ")


def remedy_counts(values):
    """``{remedy: count}`` from a run's metrics or archived dataset (0 where the run did not record it)."""
    return {name: int(values[name]) if name in values else 0 for name in REMEDIES}


def remedy_texts(counts, amounts, amount_text, named=False):
    """Each remedy's count as text (``named``: followed by its words), in :data:`REMEDIES` order, then
    ``(amount_text(amount))`` where it has an amount and was applied; ``amounts``: ``{amount name: value}``."""
    out = []
    for name in REMEDIES:
        text = f"{counts[name]} {label(name)}" if named else str(counts[name])
        if name in AMOUNTS and counts[name]:
            text += f" ({amount_text(amounts.get(AMOUNTS[name], 0.0))})"
        out.append(text)
    return out

"""The paper's own numerical scheme on the paper's scenarios, and the evidence that classifies a failing claim.

The config section ``paper_scheme`` names scenarios of the config and the
``settings`` they are run again with: ``numerics: paper`` (the scheme of the
paper's Section 3 and Appendix 7.2, :mod:`solver.collapse.presets`), and the
one departure the shipped config makes, ``pressure_relaxation: 0.3``: with the
yield limit evaluated at the step-1 pressure itself (omega = 1, the paper's
words) the iteration does not reach increments of 1e-3 on the paper's mesh by
step 2, in 1 000 or 5 000 iterations, for mu(I) and for eta = 1
(docs/validation.md: the paper's scheme).  A relaxed pressure has the same fixed
point.  Each run keeps its scenario's physics, so a claim's runs are found in
this set as in the main one (:func:`study.selection.matching`) and the report
gives every claim's value with the paper's scheme beside ours.

A failing claim is classified by its evidence (:func:`classify`):

* the paper's scheme passes it: "a property of that scheme";
* else an independent code fails it as ours does (the claims of
  :data:`study.peer_deposits.PEER_CLAIMS`, on the peer's finest level and on our
  run of the same case): "an independent code agrees with ours: not reproduced";
* else "not explained".
"""
from __future__ import annotations

from solver.errors import ParameterError
from study.peer_deposits import PEER_CLAIMS

#: The classes of a failing claim's evidence (the report's words).
SCHEME_PROPERTY = "the paper's scheme gives the paper's value: a property of that scheme"
NOT_REPRODUCED = "an independent code agrees with ours: not reproduced"
NOT_EXPLAINED = "not explained"
#: Columns a peer table (study/peer_deposits.py's table.csv) must have to be read as evidence.
PEER_COLUMNS = ("case", "law", "source", "runout_a_ratio", "wall_height")


def paper_scheme_runs(section, scenarios, source="config: paper_scheme"):
    """``(runs, names)``: ``{run name: Scenario}`` (``paper_scheme_<scenario>``: the scenario with the section's
    ``settings``) and ``{run name: scenario name}``; ``scenarios``: the config's ``{name: Scenario}``."""
    if not isinstance(section, dict) or set(section) != {"settings", "scenarios"}:
        raise ParameterError(source, section, "must be a mapping with settings and scenarios")
    settings, names = section["settings"], section["scenarios"]
    if not isinstance(settings, dict) or not isinstance(names, list) or not names:
        raise ParameterError(source, section, "settings must be a mapping, scenarios a non-empty list of names")
    runs, of = {}, {}
    for name in names:
        if name not in scenarios:
            raise ParameterError(f"{source}: scenarios", name, "must name a scenario of the config's scenarios")
        run = f"paper_scheme_{name}"
        try:
            runs[run] = scenarios[name].replace(**settings, name=run)
        except ParameterError as err:
            raise ParameterError(f"{source}: settings: {err.key}", err.value, err.rule) from None
        of[run] = name
    return runs, of


def read_peer_table(path):
    """The rows of a peer table (CSV), checked to have :data:`PEER_COLUMNS`; raises ParameterError naming the
    file and the rule."""
    import pandas as pd

    try:
        table = pd.read_csv(path)
    except (OSError, ValueError, UnicodeDecodeError) as err:
        raise ParameterError("--peer-table", path, f"cannot be read as CSV ({err})") from None
    missing = [column for column in PEER_COLUMNS if column not in table.columns]
    if missing:
        raise ParameterError("--peer-table", path, "must have the columns " + ", ".join(missing))
    return table.to_dict("records")


def peer_evidence(claim, peer_rows):
    """``(ours, peer, source)`` for a claim of PEER_CLAIMS: the claim's measure (a runout ratio - 1, or h_f /
    h0 - 1) on our run of the peer's case and on the peer's finest level; None if the table cannot say."""
    if claim.key not in PEER_CLAIMS or not peer_rows:
        return None
    law, compared = PEER_CLAIMS[claim.key]
    rows = [r for r in peer_rows if r["law"] == law]
    levels = sorted({r["source"] for r in rows if r["source"] != "ours"}, key=lambda s: int(s.split()[-1]))
    if not levels or not any(r["source"] == "ours" for r in rows):
        return None

    def value(source):
        r = next(r for r in rows if r["source"] == source)
        return float(r["wall_height"]) - 1.0 if compared is None else float(r["runout_a_ratio"])
    return value("ours"), value(levels[-1]), levels[-1]


def classify(claim, scheme_verdict, peer_rows):
    """The class of a failing claim's evidence (module docstring) and its reason in words."""
    if scheme_verdict == "pass":
        return SCHEME_PROPERTY, "the paper's scheme passes it"
    evidence = peer_evidence(claim, peer_rows)
    if evidence is not None:
        ours, peer, level = evidence
        if not claim.passes(peer) and not claim.passes(ours):
            return NOT_REPRODUCED, (f"on the peer's no-slip case the peer ({level}) gives {100 * peer:+.1f} % "
                                    f"and this model {100 * ours:+.1f} %, both outside the claim's range")
    return NOT_EXPLAINED, ("the paper's scheme fails it too" if scheme_verdict == "fail" else
                           "the paper's scheme was not run on it") + (
        "" if evidence is not None else "; no independent code speaks to it")

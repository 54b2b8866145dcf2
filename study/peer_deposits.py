"""Final deposits against an independent code: the run set, the front measures, the table, figure and report section.

The config section ``peer_deposits`` names cases.  A case is the paper's
column run with each of several viscosity laws (``laws``: a name -> the
scenario keys of that law, over the case's ``base`` keys), compared with the
final deposits h(x) another code computed for the same laws at one or more
resolutions (``levels``).  The peer's files are ``reference`` with ``{law}``
and ``{level}`` filled in: two columns, x from the upper wall and h, in units
of ``length_unit`` (m), one value per column of cells.  The first case is
Basilisk's granular solver (Lagrée, Staron & Popinet, J. Fluid Mech. 686,
2011) on the paper's column with a no-slip bed, a free-slip wall and no gate
(``config/reference/basilisk_noslip``).

A peer's VOF deposit ends in a sub-cell film and detached bits, so the last
wet cell is not a front.  Both measures of the peer's README are used, the
same way for the peer and for our archived final surface:

* A: the runout to the last x where h > :data:`FRONT_THICKNESS` (2.8 mm,
  4 grain diameters), from the column's front r0;
* B: the runout to the x that holds :data:`VOLUME_FRACTION` of the deposit's
  area (the cumulative area interpolated linearly between the cells' edges).

Each is also given relative to the case's ``reference_law`` (mu(I)) of the
same source: the ratios between laws are what the paper's claims speak of.
h_f / h0 is the height at the upper wall (the peer's first cell).  Nothing
here passes or fails: the peer moves by 2-4 cm between its levels, so it is
evidence for the claims (:data:`PEER_CLAIMS`), not a tolerance.
"""
from __future__ import annotations

import math
from typing import Dict, List

import numpy as np

from solver.collapse.config import scenario_from_entries
from solver.errors import ParameterError
from solver.io.archive import scenario_of
from study.markdown import cell, header, percent, row as table_row
from study.sampling import final_surface, last_sample_above
from study.summaries import section_cases, summarise_with

#: Measure A: the last x where h exceeds this (m; 4 grain diameters of the paper's beads).
FRONT_THICKNESS = 0.0028
#: Measure B: the x holding this fraction of the deposit's area.
VOLUME_FRACTION = 0.995
#: The claims of the paper a case speaks to: claim key -> (law, the law it is compared with), or (law, None)
#: for h_f of that law; the laws by their names in a case's ``laws`` (the peer's file names: mui, eta0p1,
#: eta1, eta10); a case without one of them says nothing of that claim.
PEER_CLAIMS = {"eta1_runout": ("eta1", "mui"), "eta0p1_runout": ("eta0p1", "mui"), "eta10_different": ("eta10", "mui"),
               "height_loss": ("mui", None)}
#: Fewest rows of a peer's deposit file (a profile, not a stub).
MIN_ROWS = 10
#: A negative h above this (in the file's units) is the peer's round-off, read as 0 (Basilisk writes -3e-23).
ROUND_OFF = 1e-9


def read_deposit(path, length_unit):
    """``(x, h)`` (m) of a peer's deposit file: two finite numbers per line, x increasing and h >= 0.
    An unreadable or malformed file raises :class:`ParameterError` naming the file, the line and the rule."""
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError("peer_deposits: reference", path, f"cannot be read ({err})") from None
    rows = []
    for number, line in enumerate(lines, start=1):
        fields = line.split()
        if not fields or fields[0].startswith("#"):
            continue
        try:
            x, h = (float(v) for v in fields)
        except ValueError:
            raise ParameterError(f"{path}: line {number}", line[:80], "must be two numbers, x and h") from None
        if not (math.isfinite(x) and math.isfinite(h) and h >= -ROUND_OFF):
            raise ParameterError(f"{path}: line {number}", line[:80], f"must be finite, with h >= 0 (-{ROUND_OFF:g})")
        h = max(h, 0.0)
        if rows and x <= rows[-1][0]:
            raise ParameterError(f"{path}: line {number}", line[:80], "x must increase from line to line")
        rows.append((x, h))
    if len(rows) < MIN_ROWS:
        raise ParameterError("peer_deposits: reference", path, f"must hold at least {MIN_ROWS} rows x h")
    table = np.array(rows) * float(length_unit)
    return table[:, 0], table[:, 1]


def runout_a(x, h, r0):
    """Measure A (m): the last x where h > FRONT_THICKNESS, from r0 (NaN if nowhere)."""
    return last_sample_above(x, h, FRONT_THICKNESS) - r0


def runout_b(x, h, r0):
    """Measure B (m): the x holding VOLUME_FRACTION of the area under h(x), from r0.  The samples are the
    values of cells centred on x (the peer's) or of a fine profile (ours): the cumulative area is taken at
    the midpoints between samples and interpolated linearly."""
    edges = np.concatenate([[x[0] - 0.5 * (x[1] - x[0])], 0.5 * (x[1:] + x[:-1]), [x[-1] + 0.5 * (x[-1] - x[-2])]])
    cumulative = np.concatenate([[0.0], np.cumsum(h * np.diff(edges))])
    if cumulative[-1] <= 0.0:
        return float("nan")
    return float(np.interp(VOLUME_FRACTION * cumulative[-1], cumulative, edges) - r0)


def peer_runs(section, source="config: peer_deposits"):
    """``(runs, cases)``: ``{run name: Scenario}`` and ``{case: dict(peer=..., levels=[...], reference_law=...,
    laws={law: dict(run=name, deposits={level: (x, h)})})}``; every peer file is read and checked here."""
    runs, cases = {}, {}
    for case, where, entry in section_cases(section, source,
                                            ("peer", "reference", "length_unit", "levels", "laws", "reference_law")):
        laws, levels = entry["laws"], entry["levels"]
        if not isinstance(laws, dict) or entry["reference_law"] not in laws:
            raise ParameterError(f"{where}: reference_law", entry["reference_law"], "must be one of the case's laws")
        if not isinstance(levels, list) or not levels:
            raise ParameterError(f"{where}: levels", levels, "must be a non-empty list of the peer's resolutions")
        described = {}
        for law, values in laws.items():
            name = f"peer_{case}_{law}"
            runs[name] = scenario_from_entries(f"{where}: laws: {law}", name,
                                               {**entry.get("base", {}), **values, "snapshot_times": []})
            deposits = {level: read_deposit(entry["reference"].format(law=law, level=level), entry["length_unit"])
                        for level in levels}
            described[law] = dict(run=name, deposits=deposits)
        cases[case] = dict(peer=entry["peer"], levels=list(levels), reference_law=entry["reference_law"],
                           laws=described)
    return runs, cases


def _measures(x, h, r0, h0):
    return dict(runout_a=runout_a(x, h, r0), runout_b=runout_b(x, h, r0), wall_height=float(h[0]) / h0)


def summary_table(datasets, cases) -> List[Dict]:
    """One row per case, law and source (``ours``, then the peer's levels): the measures A and B, their ratio
    to the reference law of the same source, h_f / h0, and for ours the end of the run and its cost."""
    rows = []
    for case, entry in cases.items():
        for law, described in entry["laws"].items():
            ds = datasets[described["run"]]
            s = scenario_of(ds)
            sources = {"ours": final_surface(ds), **{f"level {level}": deposit
                                                     for level, deposit in described["deposits"].items()}}
            for source, (x, h) in sources.items():
                row = dict(case=case, law=law, source=source, run=described["run"], **_measures(x, h, s.r0, s.h0),
                           end_time=float("nan"), stop_reason="", wall_time=float("nan"), h_min=float("nan"))
                if source == "ours":     # the run's end and cost (the peer's are in its README)
                    row.update(end_time=float(ds["end_time"]), stop_reason=ds.attrs.get("stop_reason", ""),
                               wall_time=float(ds["wall_time"]), h_min=s.h_min)
                rows.append(row)
        for row in (r for r in rows if r["case"] == case):
            reference = next(r for r in rows if r["case"] == case and r["source"] == row["source"]
                             and r["law"] == entry["reference_law"])
            for measure in ("runout_a", "runout_b"):
                row[f"{measure}_ratio"] = row[measure] / reference[measure] - 1.0
    return rows


def figure(rows, datasets, cases, path, dpi=150):
    """Per case and law: h(x)/h0 of ours and the peer's levels, with the runouts A marked."""
    from study.plots import PAGE_WIDTH, plt, save      # matplotlib with the Agg backend, the study's type sizes

    panels = [(case, law) for case, entry in cases.items() for law in entry["laws"]]
    columns = 2
    fig, axes = plt.subplots(math.ceil(len(panels) / columns), columns, squeeze=False, sharex=True, sharey=True,
                             figsize=(PAGE_WIDTH, 1.9 * len(panels) / 2 + 0.6))
    for ax, (case, law) in zip(axes.flat, panels):
        entry = cases[case]
        described = entry["laws"][law]
        ds = datasets[described["run"]]
        s = scenario_of(ds)
        styles = {"ours": dict(color="C3", lw=1.2, ls="-")}
        styles.update({f"level {level}": dict(color="k", lw=0.9, ls=(":", "--", "-.")[i % 3])
                       for i, level in enumerate(entry["levels"])})
        for row in (r for r in rows if r["case"] == case and r["law"] == law):
            x, h = final_surface(ds) if row["source"] == "ours" else described["deposits"][int(row["source"].split()[1])]
            style = styles[row["source"]]
            label = "this model" if row["source"] == "ours" else f"{entry['peer'].split()[0]} {row['source']}"
            ax.plot(x / s.h0, h / s.h0, label=label, **style)
            if math.isfinite(row["runout_a"]):
                ax.axvline((s.r0 + row["runout_a"]) / s.h0, color=style["color"], lw=0.6, ls=style["ls"], alpha=0.6)
        ax.set_title(f"{law}", fontsize="small")
        ax.set_xlim(0, 4.0)
        ax.set_ylim(0, 1.05)
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("x / h0 (from the upper wall)")
    for ax in axes[:, 0]:
        ax.set_ylabel("h / h0")
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize="small", loc="upper right")
    fig.suptitle("Final deposits against an independent code (no-slip bed); vertical lines: the runouts A "
                 f"(last h > {1e3 * FRONT_THICKNESS:g} mm)")
    fig.tight_layout()
    save(fig, path, dpi)


def peer_values(rows, case, claim):
    """``{source: value}`` of one claim of :data:`PEER_CLAIMS` for one case: the runout ratio A / B to the
    law it is compared with (``"+x % / +y %"``), or h_f / h0."""
    law, compared = PEER_CLAIMS[claim]
    values = {}
    for row in (r for r in rows if r["case"] == case and r["law"] == law):
        if compared is None:
            values[row["source"]] = f"h_f / h0 = {row['wall_height']:.3f}"
        else:
            values[row["source"]] = f"{percent(row['runout_a_ratio'])} / {percent(row['runout_b_ratio'])}"
    return values


def report_section(rows, cases, figure_path=None):
    """Markdown section of the reproduction report."""
    from study.claims import CLAIMS

    statements = {claim.key: claim.statement for claim in CLAIMS}
    lines = ["## Final deposits against an independent code", "",
             "The paper's column with a no-slip bed, a free-slip wall and no gate, in this model and in another "
             f"code, at each of its resolutions (study/peer_deposits.py). Runout A: to the last x where h > "
             f"{1e3 * FRONT_THICKNESS:g} mm; B: to the x holding {100 * VOLUME_FRACTION:g} % of the deposit's area; "
             "both from r0, and relative to mu(I) of the same source. No verdict: the peer's own runouts move "
             "between its levels, so it is evidence for the claims below, not a tolerance.", ""]
    if figure_path:
        lines += [f"![peer deposits]({figure_path})", ""]
    for case, entry in cases.items():
        sources = ["ours"] + [f"level {level}" for level in entry["levels"]]
        lines += [f"### {case}: {entry['peer']}", "",
                  *header("law", "source", "runout A (m)", "runout B (m)", "A, B against mu(I)", "h_f / h0")]
        for law in entry["laws"]:
            for source in sources:
                r = next(r for r in rows if r["case"] == case and r["law"] == law and r["source"] == source)
                lines.append(table_row(law, "this model" if source == "ours" else source, f"{r['runout_a']:.3f}",
                                       f"{r['runout_b']:.3f}",
                                       f"{percent(r['runout_a_ratio'])} / {percent(r['runout_b_ratio'])}",
                                       f"{r['wall_height']:.3f}"))
        lines += ["", "What the peer says of the paper's claims it can speak to (A / B against mu(I), or h_f):", "",
                  *header("claim", "the paper", *("this model (no-slip)" if s == "ours" else f"peer, {s}"
                                                  for s in sources))]
        for claim, (law, compared) in PEER_CLAIMS.items():
            if law not in entry["laws"] or compared not in (None, *entry["laws"]):
                continue            # a case without those laws says nothing of the claim
            values = peer_values(rows, case, claim)
            lines.append(table_row(f"`{claim}`", cell(statements[claim]), *(values[s] for s in sources)))
        ours = [r for r in rows if r["case"] == case and r["source"] == "ours"]
        lines += ["", *header("run", "h_min (mm)", "end (s)", "stop", "wall (s)")]
        for r in ours:
            lines.append(table_row(f"`{r['run']}`", f"{1e3 * r['h_min']:g}", f"{r['end_time']:.3f}",
                                   cell(r["stop_reason"]), f"{r['wall_time']:.0f}"))
        lines.append("")
    return "\n".join(lines) + "\n"


#: The peer summary (:func:`study.summaries.summary_main`): the table, the figure, the report section.
summarise = summarise_with(summary_table, figure, report_section, "Final deposits against an independent code")


def reference_paths(section):
    """The peer files of every case (inputs of the pipeline's rules)."""
    return [entry["reference"].format(law=law, level=level) for entry in (section or {}).values()
            for law in entry.get("laws", {}) for level in entry.get("levels", [])]

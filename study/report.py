"""The reproduction report: claim by claim, what the paper says and what this run gives.

Built from the archived runs only (``{scenario name: dataset}``), so it can
be regenerated without rerunning anything.  Family tables list every run of
the config that differs from a paper scenario only in the compared keys, so
a scenario added to the config appears where it belongs.
"""
from __future__ import annotations

import datetime
import os

from solver.atomic import write_text
from solver.io.archive import code_version, scenario_of
from study.claims import CLAIMS, MASS_CLAIM, evaluate
from study.figures import FIGURES
from study.markdown import cell, header, percent, row
from study.error_bars import runout_error_bars
from study.paper_scheme import classify
from study.selection import family, matching, scenario_label

#: How a verdict is shown in the claims table.
MARKS = {"pass": "PASS", "fail": "**FAIL**", "not run": "not run"}
#: (title, physics of the reference run, keys that vary within the family)
FAMILIES = [
    ("Rheology at theta = 0 (Figures 6-8)", {}, ("law", "eta", "eta_min", "mu_2", "I0", "k")),
    ("Rheology at theta = 16 deg (Figure 13)", {"theta": 16.0}, ("law", "eta", "eta_min", "mu_2", "I0", "k")),
    ("Release at theta = 0, eta = 1 (Figure 14)", dict(law="constant", eta=1.0), ("gate", "gate_speed")),
    ("Release at theta = 16 deg, eta = 1 (Figure 15)", dict(law="constant", eta=1.0, theta=16.0),
     ("gate", "gate_speed")),
    ("Bed condition, eta = 1 (Figures 16-17)", dict(law="constant", eta=1.0), ("bed", "mu_b", "gate", "gate_speed")),
    ("Upper-wall friction, eta = 1 (Section 4.2)", dict(law="constant", eta=1.0), ("mu_w",)),
    ("Slope, mu(I)", {}, ("theta",)),
]


def _metrics_table(datasets, names, reference=None, error_bars=None):
    """The metrics of the runs ``names``; with ``error_bars`` (``{name: (error, method)}``,
    :func:`study.error_bars.runout_error_bars`) a column of r_f's mesh error and how it was estimated."""
    bars = error_bars is not None
    lines = header("scenario", "settings", "r_f (m)", *(["r_f mesh error (method)"] if bars else []), "h_f (m)",
                   "t_f (s)", "end (s)", "mass drift", "steps", "ALG its", "wall (s)")
    ref = datasets[reference] if reference else None
    for name in names:
        ds = datasets[name]
        s = scenario_of(ds)
        r = float(ds["runout"])
        vs = f" ({percent(r / float(ref['runout']) - 1)})" if ref is not None and name != reference else ""
        bar = []
        if bars:
            error, method = error_bars.get(name, (float("nan"), "no mesh ladder of this scenario"))
            share = percent(error / r, 1, signed=False) if r else "n/a"
            bar = [f"{error * 1e3:.1f} mm ({share}; {method})" if error == error else method]
        lines.append(row(name, f"{scenario_label(s)}, theta {s.theta:g}, h_min {s.h_min:g}, dt {s.dt:g}",
                         f"{r:.4f}{vs}", *bar, f"{float(ds['final_height']):.4f}",
                         f"{float(ds['front_stop_time']):.3f}",
                         f"{float(ds['end_time']):.3f}", percent(float(ds["mass_drift"]), 3), int(ds["steps"]),
                         int(ds["total_iterations"]), f"{float(ds['wall_time']):.0f}"))
    return lines


def claim_rows(datasets, mass=True):
    """``[(claim, verdict, text)]``; verdict ``not run`` when a run it needs is not in the config; the mass
    claim last, over every run (``mass`` False: without it)."""
    scenarios = {name: scenario_of(ds) for name, ds in datasets.items()}
    out = []
    for claim in CLAIMS:
        runs = {role: matching(scenarios, **wanted) for role, wanted in claim.roles.items()}
        missing = [role for role, found in runs.items() if not found]
        if missing:
            out.append((claim, "not run", "needs " + ", ".join(
                f"{role} ({claim.roles[role] or 'the paper set-up'})" for role in missing)))
            continue
        chosen = {role: datasets[found[0].name] for role, found in runs.items()}
        verdict, text = evaluate(claim, chosen)
        names = ", ".join(sorted({found[0].name for found in runs.values()}))
        out.append((claim, verdict, f"{text} [{names}]" if names else text))
    if mass:
        verdict, text = evaluate(MASS_CLAIM, datasets)
        out.append((MASS_CLAIM, verdict, text))
    return out


def left_out(scheme_datasets, peer_rows, ladder_rows):
    """The sentence that names what this report lacks because its runs were not given, or None.

    ``make paper`` runs the paper's scenarios alone: without the paper's scheme, the peer comparison and the
    mesh ladders the report has no scheme column, no class of a failing claim by its evidence and no error bar
    on r_f, and says so rather than leaving a reader to guess.
    """
    missing = []
    if not scheme_datasets:
        missing.append("the claims' column of the paper's scheme (no runs of it)")
    if not scheme_datasets and not peer_rows:
        missing.append("each failing claim's class by its evidence (neither the paper's scheme nor the peer table)")
    elif not peer_rows:
        missing.append("the independent code's evidence in the failing claims' classes (no peer table)")
    if ladder_rows is None:
        missing.append("the mesh error of each scenario's r_f (no mesh ladders' table)")
    if not missing:
        return None
    return ("Left out of this report: " + "; ".join(missing) + ". The whole study (`make figures`, "
            "`config/config.yaml`) runs them; the paper's scenarios alone (`make paper`) leave them out.")


def build_report(datasets, figure_dir, report_path, config_name="config", extra_sections=(), scheme_datasets=None,
                 peer_rows=None, ladder_rows=None):
    """Write the report (Markdown) with the figures of ``figure_dir`` embedded.

    ``extra_sections``: Markdown texts appended before the figures (e.g. the
    speed-against-error section of :func:`study.speed_vs_error.report_section`).
    ``scheme_datasets``: the runs of the paper's scheme (:mod:`study.paper_scheme`), each claim's value with
    them beside ours; ``peer_rows``: the peer table (:mod:`study.peer_deposits`); with them each failing
    claim is classified by its evidence (:func:`study.paper_scheme.classify`); ``ladder_rows``: the mesh
    ladders' table (:mod:`study.mesh_ladders`), which gives each scenario with a ladder of its name the
    error bar of its r_f in the metrics table.
    """
    rows = claim_rows(datasets)
    # the claims with the paper's scheme (the mass claim is the main runs' own)
    scheme = ({claim.key: (verdict, text) for claim, verdict, text in claim_rows(scheme_datasets, mass=False)}
              if scheme_datasets else {})
    counts = {v: sum(1 for _, verdict, _ in rows if verdict == v) for v in ("pass", "fail", "not run")}
    missing = left_out(scheme_datasets, peer_rows, ladder_rows)
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# Reproduction report: Ionescu, Mangeney, Bouchut & Roche (2015)",
        "",
        f"Generated {when} by `study.report` from {len(datasets)} archived runs of `{config_name}` "
        f"(code {code_version()}). Every number below is computed from `results/<scenario>/collapse.nc`; "
        "the tolerances are ours, since the paper's numbers are approximate (\"about\", \"almost the same\").",
        "",
        f"**{counts['pass']} of {len(rows)} claims pass, {counts['fail']} fail, {counts['not run']} not run** "
        "(a claim is not run when a scenario it needs is not in the config).",
        "",
        *([missing, ""] if missing else []),
        "## Claims",
        "",
        *header("#", "section", "the paper says", "this run gives", "pass if", "verdict",
                *(["the paper's scheme (verdict)"] if scheme_datasets else [])),
    ]
    for i, (claim, verdict, text) in enumerate(rows, 1):
        marks = [MARKS[verdict]]
        if scheme_datasets and claim.key in scheme:
            scheme_verdict, scheme_text = scheme[claim.key]
            marks.append(cell(scheme_text) + f" ({MARKS[scheme_verdict]})")
        elif scheme_datasets:
            marks.append("")
        lines.append(row(i, claim.section, cell(claim.statement), cell(text), cell(claim.tolerance), *marks))
    failing = [(i, claim) for i, (claim, verdict, _) in enumerate(rows, 1) if verdict == "fail"]
    if failing:
        lines += ["", "### Why the failing claims fail", "",
                  "What our measurements say of each failure (`study/claims.py`, each claim's `departure`)"
                  + (", and its class by the evidence of the paper's scheme and of an independent code "
                     "(`study/paper_scheme.py`)" if scheme_datasets or peer_rows else "") + ":", ""]
        for i, claim in failing:
            text = f"- claim {i} (`{claim.key}`): {claim.departure or 'Not explained by a measurement yet.'}"
            if scheme_datasets or peer_rows:
                kind, reason = classify(claim, scheme.get(claim.key, ("not run", ""))[0], peer_rows)
                text += f" **Class: {kind}** ({reason})."
            lines.append(text)
    lines += ["", "## Metrics of every run", ""]
    error_bars = None
    if ladder_rows is not None:
        error_bars = runout_error_bars(ladder_rows, {name: scenario_of(ds) for name, ds in datasets.items()})
        lines += ["The mesh error of r_f comes from the mesh ladder of the same scenario (the section on mesh "
                  "ladders): its estimate at the ladder's level of the run's h_min (matched on h_min alone; the "
                  "ladder's steps, h_max and end time are its own).", ""]
    lines += _metrics_table(datasets, sorted(datasets), error_bars=error_bars)
    scenarios = {name: scenario_of(ds) for name, ds in datasets.items()}
    lines += ["", "## Families", "",
              "Each table lists every run that differs from the named paper scenario only in the compared keys; "
              "r_f in brackets is relative to the first run.", ""]
    for title, wanted, vary in FAMILIES:
        members = [s.name for s in family(scenarios, vary, **wanted)]
        reference = [s.name for s in matching(scenarios, **wanted)]
        if len(members) < 2:
            continue
        first = reference[0] if reference and reference[0] in members else members[0]
        ordered = [first] + [m for m in members if m != first]
        lines += [f"### {title}", ""] + _metrics_table(datasets, ordered, reference=first) + [""]
    for section in extra_sections:
        lines += [section, ""]
    here = os.path.dirname(os.path.abspath(report_path))
    lines += ["## Figures", ""]
    for figure in FIGURES:
        png = os.path.join(figure_dir, f"{figure.name}.png")
        lines += [f"### Figure {figure.number}: {figure.caption}", "",
                  f"![Figure {figure.number}]({os.path.relpath(png, here)})" if os.path.exists(png) else
                  "Not drawn: a run it needs is not in the config.", ""]
    deposits = os.path.join(figure_dir, "deposits.png")
    if os.path.exists(deposits):
        lines += ["### Deposits of every run", "", f"![deposits]({os.path.relpath(deposits, here)})", ""]
    write_text(report_path, "\n".join(lines) + "\n")
    return counts

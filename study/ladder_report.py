"""The mesh ladders' report section, figure and summary (:mod:`study.mesh_ladders` measures; this module
writes): each ladder's values, differences, orders, trend and Richardson estimate, the sweeps that are ladders
themselves, the change each setting makes at a level against the mesh difference, and the figure of the
differences and of the final tips."""
from __future__ import annotations

import math

import numpy as np

from solver.collapse.energy import SHARE_LABELS, SHARES
from solver.io.archive import scenario_of
from solver.mesh.envelope import upper_envelope
from study.markdown import cell, header, percent, row as table_row
from study.mesh_ladders import (DEPOSIT_DIFFERENCE, QUANTITIES, THRESHOLDS, TIP_THICKNESS, TRENDS, cause_changes,
                                changes_of_edges, convergence, deposit_measures, ladder_table, threshold_key)
from study.summaries import figure_link


def _mm(value):
    return f"{value * 1e3:.2f}" if np.isfinite(value) else "-"


def _value(quantity, value):
    if not np.isfinite(value):
        return "-"
    return f"{value:.4f}" if QUANTITIES.get(quantity, ("", "", "1"))[2] == "m" else (
        f"{value:.3f}" if quantity in QUANTITIES else percent(value, 2, signed=False))


def _change(quantity, value):
    """A change or an error of a quantity: mm for lengths, s for times."""
    unit = QUANTITIES[quantity][2]
    return f"{value * 1e3:.2f} mm" if unit == "m" else f"{value:.3f} s" if unit == "s" else f"{value:.3g}"


def _orders(entry):
    return " / ".join(f"{p:.2f}" if np.isfinite(p) else "none" for p in entry["orders"]) or "-"


def _symbol(quantity):
    return (QUANTITIES.get(quantity) or DEPOSIT_DIFFERENCE)[0]


def verdicts(entries):
    """``{case: {trend: [symbols of the quantities with that trend]}}`` (:data:`TRENDS`)."""
    out = {}
    for e in entries:
        if e["trend"] is not None:
            out.setdefault(e["case"], {key: [] for key in TRENDS})[e["trend"]].append(_symbol(e["quantity"]))
    return out


def _convergence_cells(e):
    """The cells of one :func:`convergence` entry: quantity, values, differences, orders, trend, Richardson."""
    unit = QUANTITIES.get(e["quantity"], ("", "", "1"))[2]
    diffs = " / ".join("-" if not np.isfinite(d) else f"{d * 1e3:+.2f} mm" if unit == "m" else
                       f"{d:+.3f} s" if unit == "s" else percent(d, 2, signed=False) for d in e["differences"])
    if "error" not in e:
        richardson_cells = ["-", "-"]
    elif e["converges"]:
        richardson_cells = [_value(e["quantity"], e["extrapolated"]),
                            f"{_change(e['quantity'], e['error'])} ({percent(e['relative_error'], 2, False)})"]
    else:        # no order: the last change is shown, and it estimates nothing
        richardson_cells = ["-", f"none (last change {_change(e['quantity'], abs(e['differences'][-1]))})"]
    verdict = "a level failed" if e.get("failed") else TRENDS.get(e["trend"], "-")
    return (_symbol(e["quantity"]), " / ".join(_value(e["quantity"], v) for v in e["values"])
            if e["quantity"] != "deposit_difference" else "-", diffs, _orders(e), verdict, *richardson_cells)


#: The shares that may have either sign (the others are dissipations, >= 0).
SIGNED_SHARES = ("mesh_change", "unbalanced")


def _energy_table(levels):
    """Where gravity's work went at each level (per cent of it), for the levels whose archives have the
    energy budget (the rows' ``gravity_work`` and ``share_<name>``, :func:`solver.collapse.energy.final_shares`);
    no lines if none has."""
    works = [r.get("gravity_work", float("nan")) for r in levels]
    if not any(math.isfinite(work) for work in works):
        return []
    lines = ["", "Where gravity's work went, to the end of each level's run (per cent of the work; "
             "solver.collapse.energy):", ""]
    lines += header("h_min", "gravity's work (J/m)", *(SHARE_LABELS[name] for name in SHARES))
    for r, work in zip(levels, works):
        cells = (["n/a: archived without the budget"] + ["-"] * len(SHARES)
                 if not math.isfinite(work) else
                 [f"{work:.4f}", *(percent(r[f"share_{name}"], 2, signed=name in SIGNED_SHARES) for name in SHARES)])
        lines.append(table_row(f"{r['h_min'] * 1e3:g} mm", *cells))
    return lines


def report_section(rows, entries, changes, figure_path=None, sweep_entries=()):
    """Markdown section of the reproduction report: the ladders, their orders, the causes; ``entries`` those of
    the ladders (:func:`convergence`), ``sweep_entries`` those of the sweeps that are ladders themselves."""
    lines = ["## Mesh ladders: which quantities converge", "",
             "Each case runs its ladder (h_min divided by a fixed ratio, the time step as the config "
             "sets it) and the sweeps that change one setting at some of its meshes. Runouts at a thickness are "
             "read off the final free surface's edges; e is the L1 difference of the final surface from the "
             f"coarser level's over x < x(h > {TIP_THICKNESS * 1e3:g} mm), relative to the deposit area there. "
             "An observed order comes from each pair of consecutive differences of one sign; a quantity converges "
             "on the ladder when its last difference is smaller than the one before and of the same sign (its "
             "last order is positive) and, on four levels or more, the one before shrank the same way (else it "
             "shrinks at the last level only, not yet an order), and Richardson over the last three levels then "
             "gives the finest level's error estimate; when the last difference is smaller but of the other sign "
             "the differences shrink but alternate.", ""]
    if figure_path:
        lines += [f"![mesh ladders]({figure_path})", ""]
    for case, trends in verdicts(entries).items():
        lines.append(f"- **{case}**: " + "; ".join(f"{TRENDS[key]}: {', '.join(found)}"
                                                   for key, found in trends.items() if found) + ".")
    for case in dict.fromkeys(e["case"] for e in entries):
        case_entries = [e for e in entries if e["case"] == case]
        levels = sorted((r for r in rows if r["case"] == case and r["ladder"]), key=lambda r: r["level"])
        lines += ["", f"### {case}", "",
                  "Levels (h_min / dt / wall time / steps / remeshes / the remeshes' change of the free surface, "
                  "the sum of int |h_new - h_old| dx over the column's area / end): " + "; ".join(
                      f"{r['h_min'] * 1e3:g} mm / {r['dt'] * 1e3:g} ms / {r['wall_time']:.0f} s / {r['steps']} / "
                      f"{r['remeshes']} / {percent(r['remesh_surface_change'] / r['initial_area'], 2, signed=False)} / "
                      + (cell(r["stop_reason"]) if r["failed"] else
                         f"{r['end_time']:.3f} s, {cell(r['stop_reason'].split(' (')[0])}")
                      for r in levels), ""]
        lines += header("quantity", "values at the levels", "differences", "observed orders", "trend",
                        "Richardson: extrapolated", "error of the finest level")
        lines += [table_row(*_convergence_cells(e)) for e in case_entries]
        lines += _energy_table(levels)
        case_sweeps = [e for e in sweep_entries if e["case"] == case]
        if case_sweeps:
            lines += ["", "The sweeps that are ladders themselves, the ladder with one setting changed at every "
                      "level (h_min " + " / ".join(f"{h * 1e3:g}" for h in case_sweeps[0]["h_min"]) + " mm or "
                      "as many of them as the sweep has):", ""]
            lines += header("sweep", "quantity", "values at the levels", "differences", "observed orders", "trend",
                            "Richardson: extrapolated", "error of the finest level")
            lines += [table_row(e["sweep"], *_convergence_cells(e)) for e in case_sweeps]
        case_changes = [c for c in changes if c["case"] == case]
        if case_changes:
            lines += ["", "The change each setting makes at a level, against the mesh difference from that level "
                      "to the next finer one (mm; e in per cent of the deposit):", ""]
            shown = ("runout", *(threshold_key(t) for t in THRESHOLDS[1:]))       # the thinnest is near r_f
            lines += header("sweep", "h_min", *(f"{_symbol(q)}: change / mesh" for q in shown),
                            "e against the ladder's", "wall time ratio")
            for c in case_changes:
                if c["failed"]:
                    lines.append(table_row(c["sweep"], f"{c['h_min'] * 1e3:g} mm", "failed",
                                           *["-"] * (len(shown) + 1)))
                    continue
                pairs = [f"{_mm(c[q])} / {_mm(c[q + '_mesh'])}" for q in shown]
                lines.append(table_row(c["sweep"], f"{c['h_min'] * 1e3:g} mm", *pairs,
                                       percent(c["deposit_difference"], 2, signed=False), f"{c['wall_ratio']:.2f}"))
    return "\n".join(lines) + "\n"


def figure(rows, entries, datasets, edges, path, dpi=150):
    """For each case (four to a row), above: the differences between consecutive levels of each quantity against
    h_min (log-log, relative to the finest value; e itself), with a slope of order 1; below: the final surfaces of
    the ladder near the tip, with the thicknesses of the runouts."""
    from study.plots import PAGE_WIDTH, plt, save      # matplotlib with the Agg backend, the study's type sizes

    cases = list(dict.fromkeys(e["case"] for e in entries))
    columns = min(len(cases), 4)
    pairs = -(-len(cases) // columns)
    fig, axes = plt.subplots(2 * pairs, columns, figsize=(PAGE_WIDTH, 3.0 * 2 * pairs), squeeze=False)
    for index in range(len(cases), pairs * columns):          # the empty places of the last row
        for ax in axes[2 * (index // columns):2 * (index // columns) + 2, index % columns]:
            ax.set_visible(False)
    for index, case in enumerate(cases):
        row, j = 2 * (index // columns), index % columns
        ax = axes[row, j]
        plotted = []
        for e in (e for e in entries if e["case"] == case):
            h = np.asarray(e["h_min"][1:]) * 1e3
            d = np.abs(np.asarray(e["differences"], float))
            if e["quantity"] in QUANTITIES and e["values"][-1]:
                d = d / abs(e["values"][-1])
            ok = np.isfinite(d) & (d > 0)
            style = "o-" if e["quantity"] != "deposit_difference" else "s--"
            ax.plot(h[ok], d[ok], style, label=_symbol(e["quantity"]))
            plotted += list(d[ok])
        if plotted:
            h = np.asarray(next(e for e in entries if e["case"] == case)["h_min"][1:]) * 1e3
            ax.plot(h, max(plotted) * h / h[0] / 2, "k:", lw=1, label="order 1")
        ax.set_xscale("log")
        ax.set_yscale("log")
        finer = [h * 1e3 for h in next(e for e in entries if e["case"] == case)["h_min"][1:]]
        ax.set_xticks(finer, [f"{h:g}" for h in finer])
        ax.set_xticks([], minor=True)
        ax.invert_xaxis()
        ax.set_xlabel("h_min of the finer level (mm)")
        ax.set_ylabel("|difference| / value (e: itself)")
        ax.set_title(case)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="x-small")
        ax = axes[row + 1, j]
        levels = sorted((r for r in rows if r["case"] == case and r["ladder"] and not r["failed"]),
                        key=lambda r: r["level"])
        if levels:
            r0 = scenario_of(datasets[levels[0]["run"]]).r0
            tips = [r[threshold_key(THRESHOLDS[-1])] + r0 for r in levels]
            x = np.linspace(min(tips) - 0.1, max(r["runout"] for r in levels) + r0 + 0.01, 600)
            for r in levels:
                ax.plot(x, 1e3 * upper_envelope(edges[r["run"]], x),
                        label=f"h_min {r['h_min'] * 1e3:g} mm")
            for t in THRESHOLDS:
                ax.axhline(t * 1e3, color="grey", lw=0.6, ls=":")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("final h (mm)")
        ax.legend(fontsize="x-small")
    fig.suptitle("Mesh ladders: differences between levels, and the final tips")
    fig.tight_layout()
    save(fig, path, dpi)


def summarise(args, section, membership, datasets):
    """The summary of the ladders (:func:`study.summaries.summary_main`): the table, the figure at
    ``args.figure``, the report section, the table's title and its column attributes."""
    measures = {name: deposit_measures(ds) for name, ds in datasets.items()}     # each final state read once
    edges = {name: measured["edges"] for name, measured in measures.items()}
    rows = ladder_table(datasets, section, membership, measures)
    entries = convergence(rows, sweeps=True)
    sweep_entries = [e for e in entries if e["sweep"] is not None]
    entries = [e for e in entries if e["sweep"] is None]
    changes = changes_of_edges(edges, cause_changes(rows))
    figure(rows, entries, datasets, edges, args.figure, args.dpi)
    attrs = {name: dict(long_name=long_name, units=units) for name, (_, long_name, units) in QUANTITIES.items()}
    attrs["deposit_difference"] = dict(long_name=DEPOSIT_DIFFERENCE[1], units=DEPOSIT_DIFFERENCE[2])
    return (rows, report_section(rows, entries, changes, figure_link(args), sweep_entries),
            "Mesh ladders of the collapse (study/mesh_ladders.py)", attrs)

"""Numerical stability on hard cases: the run set, the checks of each run, the summary table, figure and report.

The config section ``hard_cases`` names cases (scenario entries: low
viscosity, high bed friction, adherence, a slope close to the friction
angle, tall columns, no gate, a large time step, a coarse and a fine mesh),
settings shared by every run (``base``), and the mesh of the refined
partner of each case (``refined``).  Every case is run at the base mesh
and at the refined one, except cases that set their own mesh (``h_min``):
they are run once, as steps of the mesh ladder of their law.

Each run is checked (:data:`CHECKS`): it ended at rest or at t_max (no
failure), every archived number is finite (the mu(I) law's sqrt(p) and
1/||D|| at the zero-pressure free surface and in rigid zones), the mass
(area) deviated by less than 0.8 %, and the kinetic energy never exceeded
the potential energy released by more than 1 % of the largest released
energy.  The change of r_f and h_f under refinement is reported, and
flagged when above :data:`REFINEMENT_TOLERANCE`.
"""
from __future__ import annotations

import math
from typing import Dict, List

import numpy as np

from solver.collapse.config import scenario_from_entries
from solver.errors import ParameterError
from solver.fields import RUN_EVENTS
from solver.io.archive import run_failed, scenario_of
from study.markdown import cell, header, percent, row as table_row
from study.remedies import AMOUNTS, REMEDIES, label, remedy_counts, remedy_texts
from study.sampling import final_surface
from study.summaries import figure_link

#: The largest relative area deviation of a run allowed (the paper's "< 0.8 %").
MASS_TOLERANCE = 0.008
#: Largest allowed max_t (E_k - (E_p(0) - E_p(t))) relative to the largest energy released.
ENERGY_TOLERANCE = 0.01
#: Relative change of r_f under refinement above which a case is flagged.
REFINEMENT_TOLERANCE = 0.05

#: name -> what a run must satisfy (the columns of the summary's verdict).
CHECKS = {
    "completed": "ended at rest or at t_max (no failure)",
    "finite": "every archived number is finite (no NaN; no inf except I = 2||D||k/sqrt(p) where p <= 0, eq. 10)",
    "mass": f"largest area deviation below {100 * MASS_TOLERANCE:g} %",
    "energy": f"E_k <= potential energy released + {100 * ENERGY_TOLERANCE:g} % of its maximum",
}


def hard_case_runs(section, source="config: hard_cases"):
    """``(runs, levels)``: ``{run name: Scenario}`` and ``{case: [run names, base then refined]}``."""
    if not isinstance(section, dict):
        raise ParameterError(source, section, "must be a mapping with cases, base and refined")
    for key in ("cases", "refined"):
        if key not in section:
            raise ParameterError(f"{source}: {key}", None, "is required")
    cases, base, refined = section["cases"], section.get("base") or {}, section["refined"]
    if not isinstance(cases, dict) or not cases:
        raise ParameterError(f"{source}: cases", cases, "must be a non-empty mapping name -> scenario settings")
    if not isinstance(refined, dict) or not refined:
        raise ParameterError(f"{source}: refined", refined, "must be a mapping of mesh settings (h_min, h_max)")
    runs, levels = {}, {}
    for case, entries in cases.items():
        entries = entries or {}
        if not isinstance(entries, dict):
            raise ParameterError(f"{source}: cases: {case}", entries, "must be a mapping of scenario keys")
        settings = [{**base, **entries, "snapshot_times": []}]
        if "h_min" not in entries:
            settings.append({**settings[0], **refined})
        levels[case] = []
        for index, values in enumerate(settings):
            name = f"hard_{case}" + ("_refined" if index else "")
            runs[name] = scenario_from_entries(source, name, values)
            levels[case].append(name)
    return runs, levels


def energy_excess(ds):
    """max_t (E_k(t) - (E_p(0) - E_p(t))) / max_t (E_p(0) - E_p(t)); nan if the run did not record E_p."""
    if "potential_energy_released" not in ds:
        return float("nan")
    released = ds["potential_energy_released"].values
    kinetic = ds["kinetic_energy"].values
    scale = max(float(np.max(released, initial=0.0)), 1e-300)
    return float(np.max(kinetic - released, initial=0.0)) / scale


def non_finite(ds):
    """Names of the archived numeric variables with a NaN or inf.

    The inertial number I = 2 ||D|| k / sqrt(p), eq. (10), is infinite by
    definition where p <= 0 and the material deforms (the free surface):
    :func:`solver.physics.constitutive.inertial_number` returns +inf there, so only
    a NaN counts for it.  Every field the solver computes with (velocity,
    pressure, viscosity, yield limit, stresses) must be finite.
    """
    out = []
    for name, v in ds.variables.items():
        if not np.issubdtype(v.dtype, np.floating):
            continue
        values = v.values
        allowed_inf = name.endswith("_inertial_number")
        if np.any(np.isnan(values)) or (not allowed_inf and np.any(np.isinf(values))):
            out.append(name)
    return out


def run_row(case, level, ds):
    """The checks and metrics of one archived run."""
    s = scenario_of(ds)
    stop = ds.attrs.get("stop_reason", "")
    failed = run_failed(ds)
    bad = non_finite(ds)
    excess = energy_excess(ds)
    row = dict(case=case, level=level, run=ds.attrs["scenario_name"], law=s.law, h_min=s.h_min, h_max=s.h_max,
               dt=s.dt, stop_reason=stop, end_time=float(ds["end_time"]), runout=float(ds["runout"]),
               final_height=float(ds["final_height"]), front_stop_time=float(ds["front_stop_time"]),
               max_mass_deviation=float(ds["max_mass_deviation"]), mass_drift=float(ds["mass_drift"]),
               energy_excess=excess, max_speed_end=float(ds["max_speed"].values[-1]),
               steps=int(ds["steps"]), wall_time=float(ds["wall_time"]), non_finite=" ".join(bad))
    row.update(remedy_counts(ds))
    for amount in AMOUNTS.values():    # areas, as a fraction of the initial area
        row[amount] = float(ds[amount]) / float(ds["initial_area"]) if amount in ds else 0.0
    row["completed"] = not failed
    row["finite"] = not bad
    row["mass"] = abs(row["max_mass_deviation"]) < MASS_TOLERANCE
    row["energy"] = bool(np.isfinite(excess) and excess <= ENERGY_TOLERANCE)
    row["passed"] = all(row[check] for check in CHECKS)
    return row


def summary_table(datasets, levels) -> List[Dict]:
    """One row per run (``level`` 0 base, 1 refined), with the change of r_f and h_f under refinement on level 1."""
    rows = []
    for case, names in levels.items():
        case_rows = [run_row(case, index, datasets[name]) for index, name in enumerate(names)]
        for row in case_rows:
            row["runout_change"] = row["final_height_change"] = float("nan")
        if len(case_rows) == 2 and case_rows[0]["completed"] and case_rows[1]["completed"]:
            coarse, fine = case_rows
            fine["runout_change"] = (coarse["runout"] - fine["runout"]) / abs(fine["runout"])
            fine["final_height_change"] = (coarse["final_height"] - fine["final_height"]) / abs(fine["final_height"])
        rows += case_rows
    return rows


def figure(rows, datasets, path, dpi=150):
    """Final deposits h(x) of every case (base dashed, refined solid; equal scales), its checks in the panel title."""
    from study.plots import PAGE_WIDTH, plt, save      # matplotlib with the Agg backend, the study's type sizes

    cases = list(dict.fromkeys(row["case"] for row in rows))
    columns = 2                  # the panel titles (two lines of checks) need half the text width
    n_rows = math.ceil(len(cases) / columns)
    extents = {case: (1.15 * max(r["runout"] + scenario_of(datasets[r["run"]]).r0 for r in rows if r["case"] == case),
                      1.1 * max(scenario_of(datasets[r["run"]]).h0 for r in rows if r["case"] == case))
               for case in cases}
    tallest = max(height / max(length, 1e-9) for length, height in extents.values())
    row_height = min(3.0, (PAGE_WIDTH / columns - 0.5) * tallest) + 1.1    # + the title lines and the x label
    fig, axes = plt.subplots(n_rows, columns, figsize=(PAGE_WIDTH, row_height * n_rows + 0.4), squeeze=False)
    for ax, case in zip(axes.flat, cases):
        case_rows = [row for row in rows if row["case"] == case]
        for row in case_rows:
            ds = datasets[row["run"]]
            x, h = final_surface(ds)
            style = dict(color="C3" if not row["passed"] else "C0", lw=1.4, ls="-" if row["level"] else "--")
            ax.plot(x, h, label=f"h_min {1e3 * row['h_min']:g} mm" + ("" if row["completed"] else " (failed)"),
                    **style)
        length, height = extents[case]
        ax.set_xlim(0, length if length > 0 else 1)
        ax.set_ylim(0, height)
        ax.set_aspect("equal", adjustable="box")
        fine = case_rows[-1]
        change = (f"r_f {100 * fine['runout_change']:+.1f} % under refinement"
                  if np.isfinite(fine["runout_change"]) else "one mesh")
        worst = max(case_rows, key=lambda r: abs(r["max_mass_deviation"]))
        ax.set_title(f"{case}: {change}\nmass {100 * worst['max_mass_deviation']:+.2f} %, energy excess "
                     f"{100 * max(r['energy_excess'] for r in case_rows):.2f} %"
                     + ("" if all(r["passed"] for r in case_rows) else "\nFAILS A CHECK"))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("h (m)")
        ax.legend()
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[len(cases):]:
        ax.set_visible(False)
    fig.suptitle("Hard cases: final free surface (dashed: base mesh, solid: refined; red: a check fails)")
    fig.tight_layout()
    save(fig, path, dpi)


#: Long names and units of the table's remedy columns (the NetCDF table), from solver.fields.RUN_EVENTS.
COLUMN_ATTRS = {**{name: dict(long_name=RUN_EVENTS[name].long_name, units=RUN_EVENTS[name].units)
                   for name in REMEDIES},
                **{amount: dict(long_name=RUN_EVENTS[amount].long_name + ", relative to the initial area", units="1")
                   for amount in AMOUNTS.values()}}


def report_section(rows, figure_path=None):
    """Markdown section of the reproduction report."""
    passed = sum(row["passed"] for row in rows)
    flagged = [row for row in rows if np.isfinite(row["runout_change"])
               and abs(row["runout_change"]) > REFINEMENT_TOLERANCE]
    remedies = "; ".join(f"{label(name)}: {RUN_EVENTS[name].long_name}" + (
        ", with the area it changed in brackets (in % of the initial area)" if name in AMOUNTS else "") for name in REMEDIES)
    lines = ["## Hard cases (numerical stability)", "",
             "Every run must satisfy: " + "; ".join(CHECKS.values()) + ". The change under refinement is r_f (and "
             f"h_f) of the base mesh against the refined mesh, flagged above {100 * REFINEMENT_TOLERANCE:g} %. "
             "Energy excess: max(0, max_t (E_k - released E_p)) / max released E_p. "
             f"Remedies applied (solver/collapse/simulation.py), counted per run: {remedies}.", "",
             f"**{passed} of {len(rows)} runs pass every check; {len(flagged)} cases change by more than "
             f"{100 * REFINEMENT_TOLERANCE:g} % in r_f under refinement.**", ""]
    if figure_path:
        lines += [f"![hard cases]({figure_path})", ""]
    lines += header("case", "run", "mesh h_min (mm)", "dt (ms)", "stop", "r_f (m)", "r_f change", "h_f (m)",
                    "h_f change", "max mass dev.", "energy excess", " / ".join(
                        label(name) + (" (area)" if name in AMOUNTS else "") for name in REMEDIES),
                    "wall (s)", "checks")
    for r in rows:
        failed_checks = [name for name in CHECKS if not r[name]]
        verdict = "PASS" if not failed_checks else "FAIL: " + ", ".join(failed_checks)
        if r["non_finite"]:
            verdict += f" ({cell(r['non_finite'])})"
        lines.append(table_row(
            r["case"], f"`{r['run']}`", f"{1e3 * r['h_min']:g}", f"{1e3 * r['dt']:g}",
            cell(r["stop_reason"].split(" (")[0]), f"{r['runout']:.4f}", percent(r["runout_change"], 1),
            f"{r['final_height']:.4f}", percent(r["final_height_change"], 1), percent(r["max_mass_deviation"], 3),
            percent(max(r["energy_excess"], 0.0), 2),
            " / ".join(remedy_texts(r, r, lambda fraction: percent(fraction, 3))), f"{r['wall_time']:.0f}", verdict))
    return "\n".join(lines) + "\n"


def summarise(args, section, levels, datasets):
    """The summary of the hard cases (:func:`study.summaries.summary_main`): the table, the figure at
    ``args.figure``, the report section, the table's title and its column attributes."""
    rows = summary_table(datasets, levels)
    figure(rows, datasets, args.figure, args.dpi)
    return (rows, report_section(rows, figure_link(args)), "Hard cases of the collapse solver (study/hard_cases.py)",
            COLUMN_ATTRS)

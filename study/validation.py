"""Validation against independent references: the run set, the comparison, the table, figure and report section.

The config section ``validation`` names cases; each is a collapse
``scenario`` run on every mesh of ``meshes`` (coarse to fine) and compared
with ``reference``, a file of free-surface profiles h(x) at t = k T
(k = 0, 1, ...; T = sqrt(h0 / g)), x from the column's axis and both in
units of ``length_unit`` (m).  ``peers`` (optional) is a CSV of the front
x_f / h0 of other codes at the same times.  The first case is the collapse of
Lagrée, Staron & Popinet (J. Fluid Mech. 686, 2011) on a no-slip bed at aspect
ratio 1.42 against Staron's contact dynamics (``config/reference/lagree2011``).

The front is the reference's: x_f is the outermost x where h >= 0.01 h0
(:data:`FRONT_THICKNESS`), read off the archived profiles at t = k T, the
same way for the reference and for the runs.  A run passes when
(:data:`CHECKS`): x_f is within :data:`FRONT_TOLERANCE` of the reference at
every t >= 2 T and at the end, the final deposit is within
:data:`DEPOSIT_TOLERANCE` h0 of the reference's last profile away from the front
(x <= :data:`AWAY_FROM_FRONT` times the shorter of the two fronts), and
the mass (area) deviated by less than :data:`MASS_TOLERANCE`.
"""
from __future__ import annotations

import math
from typing import Dict, List

import numpy as np

from solver.collapse.config import scenario_from_entries
from solver.errors import ParameterError
from solver.io.archive import scenario_of
from study.markdown import header, percent, row as table_row
from study.remedies import remedy_counts
from study.sampling import last_sample_above, nearest_state
from study.summaries import section_cases, summarise_with

#: The front x_f is the outermost x where h >= FRONT_THICKNESS h0 (the reference's definition).
FRONT_THICKNESS = 0.01
#: Largest relative difference of x_f from the reference at t >= FIRST_CHECKED_TIME T and at the end.
FRONT_TOLERANCE = 0.05
FIRST_CHECKED_TIME = 2
#: Largest difference of h from the reference away from the front, in units of h0.
DEPOSIT_TOLERANCE = 0.03
#: "Away from the front": x <= AWAY_FROM_FRONT times the shorter of the two fronts.
AWAY_FROM_FRONT = 0.9
#: Largest relative area (mass) deviation of a run.
MASS_TOLERANCE = 0.005

CHECKS = {
    "front": f"x_f within {100 * FRONT_TOLERANCE:g} % of the reference at every t >= {FIRST_CHECKED_TIME} T "
             "and at the end",
    "deposit": f"the final h within {DEPOSIT_TOLERANCE:g} h0 of the reference's last for x <= {AWAY_FROM_FRONT:g} x_f",
    "mass": f"largest area deviation below {100 * MASS_TOLERANCE:g} %",
}


def read_profiles(path, length_unit):
    """The free-surface profiles of a reference file: a list of ``(x, h)`` arrays (m) on x >= 0, one per block
    (blocks separated by blank lines; block k at t = k T)."""
    blocks, current = [], []
    try:
        with open(path) as fh:
            lines = fh.read().splitlines()
    except OSError as err:
        raise ParameterError("validation: reference", path, f"cannot be read ({err.strerror})") from None
    for number, line in enumerate(lines + [""], start=1):
        fields = line.split()
        if not fields:
            if current:
                blocks.append(np.array(current) * length_unit)
                current = []
            continue
        try:
            current.append([float(fields[0]), float(fields[1])])
        except (ValueError, IndexError):
            raise ParameterError(f"{path}: line {number}", line, "must be two numbers, x and h") from None
    out = []
    for block in blocks:
        right = block[block[:, 0] >= 0.0]
        out.append((right[:, 0], right[:, 1]))
    if len(out) < 2:
        raise ParameterError("validation: reference", path, "must hold profiles at t = 0 and at least one later time")
    return out


def read_peers(path):
    """``{code: x_f / h0 per k}`` of a peers CSV (comment lines ``#``; a column ``t_over_T``, then one per code)."""
    with open(path) as fh:
        rows = [line.split(",") for line in fh.read().splitlines() if line.strip() and not line.startswith("#")]
    names, values = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    k = values[:, names.index("t_over_T")]
    return {name: dict(zip(k.astype(int), values[:, j])) for j, name in enumerate(names) if name != "t_over_T"}


def front(x, h, h0):
    """x_f: the outermost x where h >= FRONT_THICKNESS h0 (NaN if nowhere)."""
    return last_sample_above(x, h, FRONT_THICKNESS * h0, inclusive=True)


def time_unit(scenario):
    """T = sqrt(h0 / g) (s)."""
    return math.sqrt(scenario.h0 / scenario.g)


def validation_runs(section, source="config: validation"):
    """``(runs, cases)``: ``{run name: Scenario}`` and ``{case: dict(runs=[names, coarse to fine], profiles=the
    reference's (x, h) per k, peers=...)}``.  The snapshot times are set to t = k T of the reference's profiles."""
    runs, cases = {}, {}
    for case, where, entry in section_cases(section, source, ("reference", "length_unit", "scenario", "meshes")):
        meshes = entry["meshes"]
        if not isinstance(meshes, list) or not meshes:
            raise ParameterError(f"{where}: meshes", meshes, "must be a non-empty list of mesh settings")
        profiles = read_profiles(entry["reference"], float(entry["length_unit"]))
        names = []
        for index, mesh in enumerate(meshes):
            name = f"validation_{case}_{index}"
            draft = scenario_from_entries(where, name, {**entry["scenario"], **mesh, "snapshot_times": []})
            times = [k * time_unit(draft) for k in range(1, len(profiles)) if k * time_unit(draft) <= draft.t_max]
            runs[name] = scenario_from_entries(where, name, {**entry["scenario"], **mesh, "snapshot_times": times})
            names.append(name)
        cases[case] = dict(runs=names, profiles=profiles, peers=entry.get("peers"))
    return runs, cases


def profile_at(ds, t):
    """``(x, h)`` of the stored state nearest ``t`` (the final one for a run at rest before ``t``)."""
    times = ds["snapshot_time"].values
    return ds["x"].values, np.nan_to_num(ds["surface_height"].values[nearest_state(times, t)])


def run_rows(case, index, ds, profiles) -> List[Dict]:
    """One row per reference time k T >= T, and one for the end of the run (k NaN)."""
    s = scenario_of(ds)
    T = time_unit(s)
    area = ds["area"].values
    mass = float(np.max(np.abs(area / float(ds["initial_area"]) - 1.0)))
    rows = []
    # the reference times within the run's t_max; the end against the last of them
    last = min(len(profiles) - 1, int(math.floor(s.t_max / T * (1 + 1e-9))))
    for k in list(range(1, last + 1)) + [None]:
        x_ref, h_ref = profiles[last if k is None else k]
        x, h = profile_at(ds, None if k is None else k * T)
        x_f, x_f_ref = front(x, h, s.h0), front(x_ref, h_ref, s.h0)
        away = x_ref <= AWAY_FROM_FRONT * min(x_f, x_f_ref)
        deposit = float(np.max(np.abs(np.interp(x_ref[away], x, h) - h_ref[away]))) / s.h0 if away.any() else np.nan
        rows.append(dict(case=case, level=index, run=ds.attrs["scenario_name"], h_min=s.h_min, h_max=s.h_max,
                         eta_min=s.rheology.eta_min, viscosity_floor=s.rheology.viscosity_floor, t_over_T=float("nan") if k is None else float(k),
                         end_time=float(ds["end_time"]), x_f=x_f / s.h0, reference_x_f=x_f_ref / s.h0,
                         front_error=x_f / x_f_ref - 1.0, deposit_difference=deposit, max_mass_deviation=mass,
                         landings=remedy_counts(ds)["landings"],
                         wall_time=float(ds["wall_time"]), stop_reason=ds.attrs.get("stop_reason", "")))
    checked = [r for r in rows if not r["t_over_T"] < FIRST_CHECKED_TIME]
    verdict = dict(front=all(abs(r["front_error"]) <= FRONT_TOLERANCE for r in checked),
                   deposit=rows[-1]["deposit_difference"] <= DEPOSIT_TOLERANCE,
                   mass=mass < MASS_TOLERANCE)
    for r in rows:
        r.update(verdict, passed=all(verdict.values()))
    return rows


def summary_table(datasets, cases) -> List[Dict]:
    rows = []
    for case, entry in cases.items():
        for index, name in enumerate(entry["runs"]):
            rows += run_rows(case, index, datasets[name], entry["profiles"])
    return rows


def figure(rows, datasets, cases, path, dpi=150):
    """Per case: h(x)/h0 at t = k T against the reference (left), x_f(t)/h0 against the reference and peers (right)."""
    from study.plots import PAGE_WIDTH, plt, save      # matplotlib with the Agg backend, the study's type sizes

    fig, axes = plt.subplots(len(cases), 2, figsize=(PAGE_WIDTH, 3.0 * len(cases) + 0.4), squeeze=False,
                             gridspec_kw=dict(width_ratios=[1.6, 1.0]))
    for (profile_ax, front_ax), (case, entry) in zip(axes, cases.items()):
        profiles = entry["profiles"]
        finest = datasets[entry["runs"][-1]]
        s = scenario_of(finest)
        T = time_unit(s)
        for k, (x_ref, h_ref) in enumerate(profiles):
            colour = f"C{k % 10}"
            profile_ax.plot(x_ref / s.h0, h_ref / s.h0, ".", ms=1.5, color=colour, alpha=0.6)
            for index, name in enumerate(entry["runs"]):
                if k * T > scenario_of(datasets[name]).t_max * (1 + 1e-9):
                    continue
                x, h = profile_at(datasets[name], k * T)
                profile_ax.plot(x / s.h0, h / s.h0, color=colour, lw=1.0, ls="-" if index == len(entry["runs"]) - 1
                                else "--", label=f"t = {k} T" if index == len(entry["runs"]) - 1 else None)
        profile_ax.set_xlabel("x / h0 (from the axis)")
        profile_ax.set_ylabel("h / h0")
        profile_ax.set_xlim(0, 1.15 * max(front(x, h, s.h0) for x, h in profiles) / s.h0)
        profile_ax.set_ylim(0, 1.1)
        profile_ax.set_aspect("equal", adjustable="box")
        profile_ax.legend(ncol=4, fontsize="small", loc="upper right")
        profile_ax.set_title(f"{case}: h(x) at t = k T")
        k_ref = np.arange(len(profiles))
        front_ax.plot(k_ref, [front(x, h, s.h0) / s.h0 for x, h in profiles], "ko", ms=4, label="reference (CD)")
        if entry.get("peers"):
            for marker, (code, values) in zip("s^vD", read_peers(entry["peers"]).items()):
                front_ax.plot(list(values), list(values.values()), marker, mfc="none", ms=4, label=f"Basilisk {code}")
        for index, name in enumerate(entry["runs"]):
            ds = datasets[name]
            times = ds["time"].values / T
            series = ds["front_position"].values / s.h0
            front_ax.plot(times, series, lw=1.0, ls="-" if index == len(entry["runs"]) - 1 else "--",
                          color="C3", label=f"this model, h_min {1e3 * scenario_of(ds).h_min:g} mm (outermost point)")
            case_rows = [r for r in rows if r["run"] == name and np.isfinite(r["t_over_T"])]
            front_ax.plot([r["t_over_T"] for r in case_rows], [r["x_f"] for r in case_rows], "x", color="C3")
        front_ax.set_xlabel("t / T")
        front_ax.set_ylabel("x_f / h0")
        front_ax.grid(True, alpha=0.3)
        front_ax.legend(fontsize="small", loc="center right")
        front_ax.set_title("front x_f: outermost h >= 0.01 h0")
    fig.suptitle("Against contact dynamics (dots, circles) and Basilisk (squares, triangles); this model: lines "
                 "(dashed: the coarser mesh), crosses at t = k T")
    fig.tight_layout()
    save(fig, path, dpi)


def report_section(rows, cases, figure_path=None):
    """Markdown section of the reproduction report."""
    lines = ["## Validation against contact dynamics (Lagrée, Staron & Popinet 2011)", "",
             "The collapse on a no-slip bed against an independent reference (study/validation.py): the front x_f "
             f"is the outermost x where h >= {FRONT_THICKNESS:g} h0, from the axis, in units of h0, read the same "
             "way off the reference's profiles and the archived ones at t = k T (T = sqrt(h0/g)). A run passes if: "
             + "; ".join(CHECKS.values()) + ".", ""]
    if figure_path:
        lines += [f"![validation]({figure_path})", ""]
    for case, entry in cases.items():
        peers = read_peers(entry["peers"]) if entry.get("peers") else {}
        case_rows = [r for r in rows if r["case"] == case]
        runs = entry["runs"]
        lines += [f"### {case}", "",
                  *header("t", "reference x_f / h0", *(f"Basilisk {code}" for code in peers),
                          *(f"h_min {1e3 * next(r['h_min'] for r in case_rows if r['run'] == run):g} mm: x_f / h0 (error)"
                            for run in runs))]
        for k in sorted({r["t_over_T"] for r in case_rows if np.isfinite(r["t_over_T"])}) + [float("nan")]:
            at = [next(r for r in case_rows if r["run"] == run and (r["t_over_T"] == k or (np.isnan(k) and
                                                                   np.isnan(r["t_over_T"])))) for run in runs]
            lines.append(table_row("end" if np.isnan(k) else f"{k:g} T", f"{at[0]['reference_x_f']:.2f}",
                                   *(f"{v.get(int(k), float('nan')):.2f}" if np.isfinite(k) else "" for v in peers.values()),
                                   *(f"{r['x_f']:.2f} ({percent(r['front_error'], 1)})" for r in at)))
        lines += ["", *header("run", "h_min (mm)", "eta_min (Pa s)", "floor", "end (s)", "final deposit difference (h0)",
                              "max mass dev.", "landings", "wall (s)", "checks")]
        for run in runs:
            r = [row for row in case_rows if row["run"] == run]
            failed = [name for name in CHECKS if not r[0][name]]
            lines.append(table_row(f"`{run}`", f"{1e3 * r[0]['h_min']:g}", f"{r[0]['eta_min']:g}", r[0]["viscosity_floor"],
                                   f"{r[0]['end_time']:.3f}", f"{r[-1]['deposit_difference']:.3f}",
                                   percent(r[0]["max_mass_deviation"], 3), str(r[0]["landings"]),
                                   f"{r[0]['wall_time']:.0f}", "PASS" if not failed else "FAIL: " + ", ".join(failed)))
        lines.append("")
    return "\n".join(lines) + "\n"


#: The validation summary (:func:`study.summaries.summary_main`): the table, the figure, the report section.
summarise = summarise_with(summary_table, figure, report_section,
                           "Validation of the collapse solver (study/validation.py)")


def reference_paths(section):
    """The reference and peer files of every case (inputs of the pipeline's rules)."""
    return [path for entry in (section or {}).values() for path in (entry.get("reference"), entry.get("peers")) if path]

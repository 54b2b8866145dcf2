r"""Mesh ladders: which quantities of a deposit converge under refinement, with their observed orders.

The config section ``mesh_ladders`` has the shape of ``speed_vs_error``
(:func:`study.sweeps.sweep_runs`): cases (e.g. one per law), settings
shared by every run (``base``) and sweeps, each a list of levels coarse to
fine; a sweep may be limited to some cases (``{cases: [...], levels: [...]}``).
The sweeps named by ``ladder`` make each case's ladder, their levels in
order: h_min divided by one ratio q at each level (checked), and the time
step with it where the config says so.  The other sweeps repeat some of its
levels with one setting changed (the time step, the tolerance, the remeshing
schedule): the candidate causes of a ladder that does not converge, each
measured at the same meshes.  A case named like a scenario of the config is
that scenario (checked): its ladder gives the scenario's error bars.

Each run's final deposit is measured by :data:`QUANTITIES`:

- r_f, the runs' runout: the last material point, x_f - r0;
- r(h > t) for each thickness t of :data:`THRESHOLDS`: the furthest x at which
  the final free surface is thicker than t, minus r0, read exactly off the
  archived boundary edges of the final state (:mod:`solver.mesh.envelope`),
  not off the profile sampled every 2.5 mm;
- h_f and t_f;

and between consecutive levels k, k+1 of a sweep, the deposit's L1 difference
without its tip,

.. math::

    e_k = \frac{\int_0^X |h_{k+1}(x) - h_k(x)|\,dx}{\int_0^X h_{k+1}(x)\,dx},
    \qquad X = \min(x_k(h > 5\,\mathrm{mm}),\ x_{k+1}(h > 5\,\mathrm{mm})).

For a quantity with values f_1 ... f_n the differences are ``d_k = f_{k+1} - f_k``
and each pair of consecutive differences of one sign gives an observed order
``p_k = ln(|d_k| / |d_{k+1}|) / ln q``; for e_k, itself a difference,
``p_k = ln(e_k / e_{k+1}) / ln q``.  The ladder's last two differences give the
quantity's *trend* (:data:`TRENDS`): it converges when the last is smaller
than the one before and of the same sign (its last order is positive) and,
on a ladder of four levels or more, the one before shrank the same way (one
shrinking pair after a growing one is not yet an order), and
then its Richardson estimate over the last three levels
(:func:`study.sweeps.richardson`) gives the extrapolated value and
the error estimate of the finest level; it oscillates when the last is
smaller but of the other sign (the limit, if the oscillation keeps shrinking,
lies between the last two levels); otherwise it does not converge.
"""
from __future__ import annotations

import math
from typing import Dict, List

import numpy as np

from solver.collapse.energy import final_shares
from solver.collapse.presets import PRESET_KEYS
from solver.collapse.scenario import ALGORITHM_KEYS
from solver.errors import ParameterError
from solver.io.archive import run_failed, scenario_of, snapshot_meshes
from solver.mesh.envelope import last_above, surface_distance
from solver.mesh.tags import BED
from study.sweeps import (NAMED_SETTINGS, common_ratio, restricted, richardson, sweep_levels,
                          sweep_levels_and_cases, sweep_runs)

#: Thicknesses (m) whose furthest point along the bed is a runout r(h > t).
THRESHOLDS = (0.001, 0.002, 0.005)
#: Thickness (m) below which the deposit is its tip, left out of the deposit difference e_k.
TIP_THICKNESS = 0.005
#: Spacing (m) of the grid on which the deposit difference is integrated (trapezoidal rule).
DEPOSIT_GRID = 2.5e-4


def threshold_key(thickness):
    """The quantity's name of the runout at thickness ``thickness`` (m): ``runout_h2mm`` for 0.002."""
    return f"runout_h{thickness * 1e3:g}mm".replace(".", "p")


#: The measured quantities of a final deposit: name -> (symbol, long name, units).
QUANTITIES: Dict[str, tuple] = {
    "runout": ("r_f", "runout of the last material point, x_f - r0", "m"),
    **{threshold_key(t): (f"r(h>{t * 1e3:g}mm)", f"furthest point thicker than {t * 1e3:g} mm, minus r0", "m")
       for t in THRESHOLDS},
    "final_height": ("h_f", "final thickness at the upper wall", "m"),
    "front_stop_time": ("t_f", "stop time of the front", "s"),
}
#: The trend of a quantity on its ladder, from its last two differences (and the one before, where there is
#: one) -> how the report says it.  ``shrinks_once``: the last difference is smaller, of the same sign, but
#: the one before it grew; one shrinking pair after a growing one is not the asymptotic range, so no order
#: is taken from it (a Richardson value from it claims a precision the ladder has not shown).
TRENDS = {"converges": "converge", "oscillates": "shrink but alternate in sign",
          "shrinks_once": "shrink at the last level only (not yet an order)", "diverges": "do not shrink"}
#: The deposit difference to the next coarser level: (symbol, long name, units).
DEPOSIT_DIFFERENCE = ("e", "L1 difference of the final surface h(x) from the coarser level, without the tip "
                           f"(h < {TIP_THICKNESS * 1e3:g} mm), relative to the deposit area", "1")


def ladder_runs(section, source="config: mesh_ladders", scenarios=None):
    """``(runs, membership)`` of the section (:func:`study.sweeps.sweep_runs`, anchored on ``ladder``:
    the sweeps whose levels, in order, make each case's ladder), each ladder at least three levels dividing
    h_min by one ratio > 1.  With ``scenarios`` (the config's ``{name: Scenario}``), a case named like a
    scenario must be that scenario but for the settings the section sets (its error bars are the scenario's)."""
    runs, membership = sweep_runs(section, source, anchor="ladder")
    for case, names in ladders(section, membership).items():
        ladder_ratio([runs[name] for name in names], f"{source}: ladder {section['ladder']}: {case}")
    for case, name, scenario in case_scenarios(section, runs, membership, scenarios or {}):
        set_here = {key for level in [section.get("base") or {}, *all_levels(section, source)] for key in level}
        exempt = (set_here | {"snapshot_times"}) & LADDER_SETTINGS
        expected = scenario.replace(**{key: getattr(runs[name], key) for key in exempt}, name=name)
        if expected != runs[name]:
            different = sorted(k for k, v in expected.as_dict().items() if runs[name].as_dict()[k] != v)
            raise ParameterError(f"{source}: cases: {case}", {k: getattr(runs[name], k) for k in different},
                                 f"differs from the scenario '{case}' in settings other than the mesh, the steps, "
                                 "the numerics, t_max and bed_length (study.mesh_ladders.LADDER_SETTINGS): a case "
                                 "named like a scenario must be that scenario (its runouts' error bars are the "
                                 "scenario's); give it the scenario's settings (a YAML alias) or another name")
    return runs, membership


def ladder_subsection(section, cases):
    """The section reduced to the ladders of ``cases``: those cases, the sweeps of ``ladder`` (each limited to
    those cases), the stored times, nothing else; its runs are those cases' ladder runs, as in the whole
    section."""
    sweeps = {}
    for sweep in section["ladder"]:
        levels, sweep_cases = sweep_levels_and_cases(section, sweep, "config: mesh_ladders")
        kept = [case for case in sweep_cases if case in cases]
        levels = [level if not restricted(level) else {"cases": [c for c in level["cases"] if c in kept],
                                                       "settings": level["settings"]}
                  for level in levels]
        levels = [level for level in levels if not restricted(level) or level["cases"]]
        if kept and levels:
            sweeps[sweep] = {"cases": kept, "levels": levels}
    return {"cases": {case: section["cases"][case] for case in cases}, "base": section.get("base") or {},
            "ladder": [sweep for sweep in section["ladder"] if sweep in sweeps], "sweeps": sweeps,
            **({"snapshot_times": section["snapshot_times"]} if section.get("snapshot_times") else {})}


#: The settings a ladder may set over a scenario's (the mesh, the steps, the numerics; how long and how far the
#: run goes, which leaves a deposit at rest unchanged): a case named like a scenario differs from it in these only.
LADDER_SETTINGS = frozenset({"h_min", "h_max", "dt", "snapshot_times", "t_max", "bed_length", "numerics",
                             *ALGORITHM_KEYS, *PRESET_KEYS, *NAMED_SETTINGS})


def all_levels(section, source="config: mesh_ladders"):
    """Every level (settings) of every sweep of the section."""
    for sweep in section["sweeps"]:
        levels, _ = sweep_levels_and_cases(section, sweep, source)
        yield from (level["settings"] if restricted(level) else level for level in levels)


def case_scenarios(section, runs, membership, scenarios):
    """``(case, its first run, the scenario of that name)`` for each case named like a scenario."""
    for case in section["cases"]:
        if case in scenarios:
            name = next(name for name, roles in membership.items() if any(role[0] == case for role in roles))
            yield case, name, scenarios[case]


def ladders(section, membership):
    """``{case: [run names of its ladder, coarse to fine]}``: its levels of the sweeps of ``ladder``, in order."""
    levels = sweep_levels(membership)
    out = {}
    for case in section["cases"]:
        out[case] = [name for sweep in section["ladder"] for name in levels.get((case, sweep), [])]
    return out


def ladder_ratio(scenarios, source):
    """The ratio q of successive h_min of a ladder (coarse to fine), the same at every level."""
    values = [s.h_min for s in scenarios]
    ratio = common_ratio(values)
    if ratio is None:
        raise ParameterError(source, values, "must be at least three levels dividing h_min by one ratio > 1")
    return ratio


def final_surface_edges(ds):
    """The ends ``(K, 2, 2)`` (m) of the boundary edges of the final state of ``ds`` other than the bed's."""
    snap = snapshot_meshes(ds)[-1]
    edges = snap["boundary_edges"][snap["boundary_kinds"] != BED]
    return np.stack([snap["x"][edges], snap["y"][edges]], axis=-1)


def deposit_measures(ds):
    """:data:`QUANTITIES` of one archived run, and the edges of its final free surface (key ``edges``)."""
    scenario = scenario_of(ds)
    edges = final_surface_edges(ds)
    out = {name: float(ds[name]) for name in ("runout", "final_height", "front_stop_time")}
    out.update({threshold_key(t): last_above(edges, t) - scenario.r0 for t in THRESHOLDS})
    out["edges"] = edges
    return out


def deposit_difference(coarse_edges, fine_edges, tip=TIP_THICKNESS, spacing=DEPOSIT_GRID):
    """e_k (see the module's docstring) of two final surfaces given by their edges."""
    end = min(last_above(coarse_edges, tip), last_above(fine_edges, tip))
    if not np.isfinite(end) or end <= 0:
        return float("nan")
    difference, area = surface_distance(coarse_edges, fine_edges, spacing, end)
    return difference / area


def ladder_table(datasets, section, membership, measures=None) -> List[Dict]:
    """One row per run of a case's ladder (``ladder`` True, ``level`` its place on the ladder) and per run of
    another sweep (``level`` its place in the sweep): its settings, cost, end, :data:`QUANTITIES` and
    ``deposit_difference`` to the coarser level (nan at the first level, or next to a failed run).
    ``measures``: :func:`deposit_measures` of every run, if the caller has them already."""
    if measures is None:
        measures = {name: deposit_measures(ds) for name, ds in datasets.items()}
    sweep_of = {(name, case): sweep for name, roles in membership.items() for case, sweep, _ in roles
                if sweep in section["ladder"]}
    sequences = [(case, None, names) for case, names in ladders(section, membership).items()]
    sequences += [(case, sweep, names) for (case, sweep), names in sweep_levels(membership).items()
                  if sweep not in section["ladder"]]
    rows = []
    for case, own_sweep, names in sequences:
        on_ladder = own_sweep is None
        for index, name in enumerate(names):
            ds, s = datasets[name], scenario_of(datasets[name])
            failed = run_failed(ds)
            sweep = sweep_of[(name, case)] if on_ladder else own_sweep
            row = dict(case=case, sweep=sweep, level=index, run=name, ladder=on_ladder,
                       h_min=s.h_min, h_max=s.h_max, dt=s.dt, dt_control=s.dt_control, residual_tol=s.residual_tol,
                       remesh_every=s.remesh_every, wall_time=float(ds["wall_time"]), steps=int(ds["steps"]),
                       total_iterations=int(ds["total_iterations"]), remeshes=int(ds["remeshes"]),
                       remesh_surface_change=(float(ds["remesh_surface_change"]) if "remesh_surface_change" in ds
                                              else float("nan")),
                       initial_area=float(ds["initial_area"]),
                       end_time=float(ds["end_time"]), stop_reason=str(ds.attrs.get("stop_reason", "")),
                       failed=failed)
            row.update({q: float("nan") if failed else measures[name][q] for q in QUANTITIES})
            # where gravity's work went (solver.collapse.energy.SHARES as fractions of it; nan without the budget)
            row.update({key if key == "gravity_work" else f"share_{key}": value
                        for key, value in final_shares(ds).items()})
            coarser = names[index - 1] if index else None
            row["deposit_difference"] = (
                float("nan") if coarser is None or failed or run_failed(datasets[coarser]) else
                deposit_difference(measures[coarser]["edges"], measures[name]["edges"]))
            rows.append(row)
    return rows


def orders(values, ratio, differences=False):
    """Observed orders of consecutive pairs of differences (nan where the two differ in sign or one is 0).

    ``values`` are a quantity at the levels (``differences`` False) or differences between levels already
    (True: e_k)."""
    d = np.asarray(values, float) if differences else np.diff(np.asarray(values, float))
    out = []
    for a, b in zip(d, d[1:]):
        same_sign = differences or a * b > 0
        out.append(math.log(abs(a) / abs(b)) / math.log(ratio) if same_sign and a != 0 and b != 0
                   and np.isfinite(a) and np.isfinite(b) else float("nan"))
    return out


def trend(previous, last, before=None):
    """The :data:`TRENDS` key of two consecutive differences (of a quantity, or two deposit differences e,
    which are >= 0), and of the difference ``before`` them where the ladder has one: converging differences
    must have shrunk with one sign there too."""
    if not (np.isfinite(previous) and np.isfinite(last)) or abs(last) >= abs(previous):
        return "diverges"
    if not (previous * last > 0 or last == 0):
        return "oscillates"
    if before is not None and not (np.isfinite(before) and abs(previous) < abs(before) and before * previous > 0):
        return "shrinks_once"
    return "converges"


def mesh_sequences(rows, sweeps=False):
    """``(case, sweep, rows coarse to fine)``: each case's ladder (sweep None, at least two levels) and, with
    ``sweeps``, each other sweep that is a ladder itself (at least three levels, h_min divided by one ratio > 1
    at each: the ladder with one setting changed)."""
    groups = {}
    for r in rows:
        groups.setdefault((r["case"], None if r["ladder"] else r["sweep"]), []).append(r)
    for (case, sweep), levels in groups.items():
        levels = sorted(levels, key=lambda r: r["level"])
        if (len(levels) >= 2 if sweep is None else
                sweeps and common_ratio([r["h_min"] for r in levels]) is not None):
            yield case, sweep, levels


def convergence(rows, sweeps=False) -> List[Dict]:
    """Per case and quantity of its ladder (``sweep`` None) and, with ``sweeps``, of each other sweep that
    refines the mesh (:func:`mesh_sequences`): values at the levels, differences, observed orders, its trend
    (:func:`trend`; None without two differences: a failed level, or too few levels), and the Richardson
    estimate of the finest level (value, error, relative error)."""
    out = []
    for case, sweep, levels in mesh_sequences(rows, sweeps):
        ratio = levels[0]["h_min"] / levels[1]["h_min"]
        failed = any(r["failed"] for r in levels)
        for quantity in (*QUANTITIES, "deposit_difference"):
            is_difference = quantity == "deposit_difference"
            values = [r[quantity] for r in (levels[1:] if is_difference else levels)]
            p = orders(values, ratio, is_difference)
            if failed:                     # a failed level: no order from any of them
                p = [float("nan")] * len(p)
            differences = values if is_difference else list(np.diff(values))
            entry = dict(case=case, sweep=sweep, quantity=quantity, ratio=ratio, values=values, differences=differences,
                         orders=p, trend=None if failed or not p else trend(
                             differences[-2], differences[-1], differences[-3] if len(differences) > 2 else None),
                         h_min=[r["h_min"] for r in levels], failed=failed)
            entry["converges"] = entry["trend"] == "converges" if entry["trend"] else None
            if not is_difference and not failed and len(values) >= 3:
                order, extrapolated, error = richardson(values, ratio)
                entry.update(order=order, extrapolated=extrapolated, error=error,
                             relative_error=error / abs(values[-1]) if values[-1] else float("nan"))
            out.append(entry)
    return out


def cause_changes(rows) -> List[Dict]:
    """At each level of the ladder that another sweep repeats with one setting changed: the change that
    setting makes, ``|f_sweep - f_ref|``, beside the mesh difference from that level to the next finer one,
    ``|f_ref(next) - f_ref|``, for each quantity (and e: the sweep's deposit against the ladder's at that level)."""
    out = []
    for case in dict.fromkeys(r["case"] for r in rows):
        reference = {r["h_min"]: r for r in rows if r["case"] == case and r["ladder"]}
        finer = dict(zip(sorted(reference, reverse=True), sorted(reference, reverse=True)[1:]))
        for r in rows:
            if r["case"] != case or r["ladder"] or r["h_min"] not in reference:
                continue
            ref = reference[r["h_min"]]
            if r["run"] == ref["run"]:          # a level of the sweep that is the ladder's own run
                continue
            entry = dict(case=case, sweep=r["sweep"], h_min=r["h_min"], run=r["run"], reference_run=ref["run"],
                         failed=r["failed"] or ref["failed"],
                         wall_ratio=r["wall_time"] / ref["wall_time"] if ref["wall_time"] > 0 else float("nan"))
            for quantity in QUANTITIES:
                entry[quantity] = abs(r[quantity] - ref[quantity])
                nxt = reference.get(finer.get(r["h_min"]))
                entry[f"{quantity}_mesh"] = abs(nxt[quantity] - ref[quantity]) if nxt else float("nan")
            out.append(entry)
    return out


def changes_of_edges(edges, changes):
    """The deposit difference e of each sweep's run against the ladder's run at the same level (in place);
    ``edges``: ``{run: its final surface's edges}`` (:func:`final_surface_edges`)."""
    for entry in changes:
        entry["deposit_difference"] = (float("nan") if entry["failed"] else
                                       deposit_difference(edges[entry["reference_run"]], edges[entry["run"]]))
    return changes

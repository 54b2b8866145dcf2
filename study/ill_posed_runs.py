"""Where the runs are ill-posed: the linear well-posedness (:mod:`study.well_posedness`) at every stored state of
every scenario (the table, the figure and the report section of rule well_posedness).

At each snapshot of a run (the P1 pressure averaged over a cell, the cell
mean of ||D||, the cell's area and mean speed), the flowing cells
(||D|| > :data:`study.well_posedness.FLOWING`) are sorted into well-posed and
ill-posed ones by the Hadamard condition of the run's own law
(:class:`study.well_posedness.Law` of its scenario); a row gives the share of
the flowing area and of its kinetic energy that is ill-posed, the share of
the flowing area where the mu(I) floor holds, the median damped wavelength
l_d of the well-posed flowing cells and the mesh size l_d / 2 from which a
ladder would resolve it, and the median growth rate of the ill-posed cells
at the run's h_min (their rate at the mesh's shortest wave, pi / h_min).
"""
from __future__ import annotations

from typing import Dict, List

import numpy as np

from solver.io.archive import scenario_of
from study.markdown import header, percent, row as table_row
from study.well_posedness import Law, snapshot_cells, snapshot_well_posedness

#: The columns of a row: name -> (long name, units).
COLUMNS = {
    "time": ("time of the stored state", "s"),
    "flowing_fraction": ("share of the area flowing (||D|| above the threshold)", "1"),
    "ill_posed_fraction": ("share of the flowing area that is ill-posed", "1"),
    "ill_posed_energy": ("share of the flowing kinetic energy that is ill-posed", "1"),
    "floored_fraction": ("share of the flowing area where the mu(I) floor eta_min holds", "1"),
    "damped_wavelength": ("median damped wavelength l_d of the well-posed flowing cells", "m"),
    "converging_mesh": ("mesh size l_d / 2 from which the median l_d is resolved", "m"),
    "grid_growth": ("median growth rate of the ill-posed cells at the wave number pi / h_min", "s-1"),
}


def run_rows(name, ds) -> List[Dict]:
    """One row per stored state of the archived run ``ds`` (named ``name``) that has flowing cells."""
    scenario = scenario_of(ds)
    law = Law.of(scenario.rheology, rho=scenario.rho)
    rows = []
    for k in range(ds.sizes.get("snapshot", 0)):
        p, strain_rate_norm, areas, speed = snapshot_cells(ds, k)
        found = snapshot_well_posedness(p, strain_rate_norm, law, areas=areas, h=scenario.h_min, speed=speed)
        if not found["mask"].size or not np.isfinite(found["ill_posed_fraction"]):
            continue
        median = found["damped_wavelength"][1]
        rows.append(dict(scenario=name, law=law.law, eta=scenario.eta if law.law == "constant" else float("nan"),
                         theta=scenario.theta, h_min=scenario.h_min, time=float(ds[f"mesh{k}_time"]),
                         flowing_fraction=found["flowing_fraction"], ill_posed_fraction=found["ill_posed_fraction"],
                         ill_posed_energy=found["ill_posed_energy"], floored_fraction=found["floored_fraction"],
                         damped_wavelength=median, converging_mesh=median / 2, grid_growth=found["grid_growth"]))
    return rows


def summary_table(datasets) -> List[Dict]:
    """The rows of every run of ``{name: dataset}``, in that order."""
    return [row for name, ds in datasets.items() for row in run_rows(name, ds)]


def _span(values, show):
    finite = [v for v in values if np.isfinite(v)]
    if not finite:
        return "-"
    low, high = show(min(finite)), show(max(finite))
    return low if low == high else f"{low} - {high}"


def report_section(rows, figure_path=None):
    """Markdown section of the reproduction report: per run, the span over its stored flowing states."""
    lines = ["## Where the runs are ill-posed", "",
             "The Hadamard condition of each run's own law (docs/well_posedness.md, `study/well_posedness.py`) "
             "at its stored states: the flowing cells (||D|| > 0.1 1/s) that are ill-posed, as a share of the "
             "flowing area and of its kinetic energy; the median damped wavelength l_d of the well-posed flowing "
             "cells and the mesh size l_d / 2 that resolves it; the median growth rate of the ill-posed cells at "
             "the run's shortest wave pi / h_min. Spans over the stored states that flow.", ""]
    if figure_path:
        lines += [f"![ill-posed share]({figure_path})", ""]
    lines += header("run", "states", "ill-posed: area", "ill-posed: kinetic energy", "mu(I) floor holds",
                    "median l_d (cm)", "l_d / 2 (mm)", "growth at pi / h_min (1/s)")
    for name in dict.fromkeys(r["scenario"] for r in rows):
        own = [r for r in rows if r["scenario"] == name]
        share = (lambda v: percent(v, 0, signed=False))
        lines.append(table_row(
            f"`{name}`", len(own), _span([r["ill_posed_fraction"] for r in own], share),
            _span([r["ill_posed_energy"] for r in own], share), _span([r["floored_fraction"] for r in own], share),
            _span([r["damped_wavelength"] * 100 for r in own], lambda v: f"{v:.1f}"),
            _span([r["converging_mesh"] * 1e3 for r in own], lambda v: f"{v:.0f}"),
            _span([r["grid_growth"] for r in own], lambda v: f"{v:.3g}")))
    return "\n".join(lines) + "\n"


def figure(rows, path, dpi=150):
    """The ill-posed share of the flowing kinetic energy against time, one curve per run, one panel per slope."""
    from study.plots import PAGE_WIDTH, plt, save      # matplotlib with the Agg backend, the study's type sizes

    slopes = sorted({r["theta"] for r in rows})
    fig, axes = plt.subplots(1, max(len(slopes), 1), figsize=(PAGE_WIDTH, 3.6), squeeze=False)
    for ax, theta in zip(axes[0], slopes):
        for name in dict.fromkeys(r["scenario"] for r in rows if r["theta"] == theta):
            own = [r for r in rows if r["scenario"] == name]
            ax.plot([r["time"] for r in own], [100 * r["ill_posed_energy"] for r in own], "o-", label=name)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("ill-posed share of the flowing kinetic energy (%)")
        ax.set_title(f"theta = {theta:g} deg")
        ax.set_ylim(-2, 102)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    fig.suptitle("Where the runs are ill-posed (Hadamard condition of each run's law)")
    fig.tight_layout()
    save(fig, path, dpi)

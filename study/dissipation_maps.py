"""Where the flow dissipates on each ladder level: the density of the internal dissipation at one stored time.

The ladders' runs store their state at the section's ``snapshot_times`` (config ``mesh_ladders``).  For the
first of those times this draws, one row per case and one panel per level of its ladder (coarse to fine),
the cells' dissipation density sigma':D = 2 ||sigma'|| ||D|| (W/m^3, log scale, one scale for all), each
panel titled with the area that holds half of the internal dissipation rate
(:func:`solver.collapse.energy.dissipation_area`).  Bands a few cells wide whose number grows and whose
width shrinks as the mesh is refined are the grid-scale localisation of an ill-posed flow; a resolved flow
looks the same on every level.
"""
from __future__ import annotations

from typing import Dict, List, Optional

import numpy as np

from solver.collapse.energy import dissipation_area, dissipation_density
from solver.errors import ParameterError
from solver.io.archive import scenario_of, snapshot_meshes
from study.mesh_ladders import ladders
from study.sampling import nearest_state

#: Decades of the colour scale below the largest density drawn.
DECADES = 4


def map_time(section, source="config: mesh_ladders") -> float:
    """The time (s) the maps are drawn at: the first of the section's ``snapshot_times``."""
    times = section.get("snapshot_times") or []
    if not times:
        raise ParameterError(f"{source}: snapshot_times", times,
                             "must give at least one time for the maps of the dissipation (none is set)")
    return float(min(times))


def stored_state(ds, time) -> Optional[Dict]:
    """The stored state of an archive at ``time`` (the nearest, if within half its step), or None."""
    snapshots = snapshot_meshes(ds)
    if not snapshots:
        return None
    nearest = snapshots[nearest_state([s["time"] for s in snapshots], time)]
    return nearest if abs(float(nearest["time"]) - time) <= 0.5 * scenario_of(ds).dt else None


def panels(datasets, section, membership, time) -> Dict[str, List[tuple]]:
    """``{case: [(run name, h_min, stored state), ...]}`` for the ladder levels among ``datasets`` that stored
    their state at ``time``, coarse to fine; cases with none left out."""
    out = {}
    for case, names in ladders(section, membership).items():
        found = [(name, scenario_of(datasets[name]).h_min, stored_state(datasets[name], time))
                 for name in names if name in datasets]
        found = [entry for entry in found if entry[2] is not None]
        if found:
            out[case] = found
    return out


def figure(datasets, section, membership, path, dpi=150, source="config: mesh_ladders"):
    """Draw the maps (see the module docstring) to ``path``; returns ``{case: [(run, A50 in m^2), ...]}``."""
    from study.plots import PAGE_WIDTH, plt, save      # matplotlib with the Agg backend, the study's type sizes

    time = map_time(section, source)
    found = panels(datasets, section, membership, time)
    if not found:
        raise ParameterError("results", sorted(datasets), f"no ladder run stored its state at t = {time:g} s")
    columns = max(len(levels) for levels in found.values())
    fig, axes = plt.subplots(len(found), columns, figsize=(PAGE_WIDTH, 1.1 * len(found) + 0.7), squeeze=False,
                             layout="constrained")
    top = max(float(np.max(dissipation_density(snapshot), initial=1.0))
              for levels in found.values() for *_, snapshot in levels)
    vmax = np.log10(top)
    areas, image = {}, None
    for row, (case, levels) in enumerate(found.items()):
        areas[case] = []
        for column in range(columns):
            ax = axes[row, column]
            if column >= len(levels):
                ax.set_visible(False)
                continue
            name, h_min, snapshot = levels[column]
            values = np.log10(np.maximum(dissipation_density(snapshot), 10.0 ** (vmax - DECADES)))
            image = ax.tripcolor(snapshot["x"], snapshot["y"], snapshot["triangles"], facecolors=values,
                                 vmin=vmax - DECADES, vmax=vmax, cmap="magma")
            half, _ = dissipation_area(snapshot, 0.5)
            areas[case].append((name, half))
            ax.set_aspect("equal")
            ax.set_title(f"h_min {h_min * 1e3:g} mm: half in {half * 1e4:.1f} cm$^2$", fontsize="x-small")
            ax.tick_params(labelsize="xx-small")
            if column == 0:
                ax.set_ylabel(f"{case}\ny (m)", fontsize="x-small")
    fig.suptitle(f"Where the flow dissipates at t = {time:g} s: log10 of sigma':D (W/m$^3$)")
    fig.colorbar(image, ax=axes, shrink=0.8)
    save(fig, path, dpi)
    return areas

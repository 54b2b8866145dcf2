"""Figures from archived results (NetCDF, :mod:`solver.archive`); matplotlib with the Agg backend.

Labels and units come from :mod:`solver.fields`, so a figure says what the
file says.  Lengths are in metres from the upper wall (x along the bed, y
normal to it).
"""
from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .archive import scenario_of  # noqa: E402
from .fields import BED_X, SURFACE_HEIGHT  # noqa: E402


def scenario_label(scenario):
    """Short description of a run: rheology, gate, bed condition, frictions."""
    law = "mu(I)" if scenario.law == "mu_i" else f"eta = {scenario.eta:g} Pa s"
    parts = [law, "gate" if scenario.gate else "no gate"]
    parts.append("adherence" if scenario.bed == "adherence" else f"mu_b = {scenario.mu_b:g}")
    parts.append(f"mu_w = {scenario.mu_w:g}")
    return ", ".join(parts)


def save(fig, path, dpi):
    """Save atomically (``path.part.png`` then rename)."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    partial = path + ".part.png"
    fig.savefig(partial, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    os.replace(partial, partial[:-len(".part.png")])


def deposits_figure(datasets, path, dpi=150):
    """Surface profiles h(x) at the end of every run, one panel per slope angle; r_f and h_f in the legend."""
    by_slope = {}
    for ds in datasets:
        by_slope.setdefault(scenario_of(ds).theta, []).append(ds)
    slopes = sorted(by_slope)
    fig, axes = plt.subplots(len(slopes), 1, figsize=(10, 3.2 * len(slopes)), squeeze=False)
    for ax, theta in zip(axes[:, 0], slopes):
        x_end = 0.0
        for ds in sorted(by_slope[theta], key=lambda d: d.attrs["scenario_name"]):
            s = scenario_of(ds)
            h = ds["surface_height"].values[-1]
            x = ds["x"].values
            t_end = float(ds["snapshot_time"].values[-1])
            state = "at rest" if ds.attrs.get("stop_reason", "").startswith("at rest") else "still flowing"
            ax.plot(x, h, lw=1.4, label=f"{s.name} ({scenario_label(s)}): r_f = {float(ds['runout']):.3f} m, "
                                        f"h_f = {float(ds['final_height']):.3f} m, t = {t_end:.2f} s, {state}")
            x_end = max(x_end, x[h > 0].max() if np.any(h > 0) else 0.0)
        first = scenario_of(by_slope[theta][0])
        ax.plot([0, first.r0, first.r0], [first.h0, first.h0, 0], color="0.5", ls=":", lw=1, label="initial column")
        ax.set_xlim(0, 1.05 * max(x_end, first.r0))
        ax.set_ylim(0, 1.1 * first.h0)
        ax.set_title(f"End of each run (the deposit once at rest), theta = {theta:g} deg")
        ax.set_xlabel(f"{BED_X.long_name} x ({BED_X.units})")
        ax.set_ylabel(f"h ({SURFACE_HEIGHT.units})")
        ax.legend(fontsize=7, loc="upper right")
        ax.set_aspect("auto")
    fig.tight_layout()
    save(fig, path, dpi)

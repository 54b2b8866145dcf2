"""Figures from archived results (NetCDF, :mod:`solver.io.archive`); matplotlib with the Agg backend.

Labels and units come from :mod:`solver.fields`, so a figure says what the
file says.  Lengths are in metres from the upper wall (x along the bed, y
normal to it); fields are drawn on the stored unstructured meshes (P1 node
values with Gouraud shading, cell means flat).
"""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.colors import LogNorm, Normalize, TwoSlopeNorm  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402
from matplotlib.tri import Triangulation  # noqa: E402

from solver.atomic import atomic_output  # noqa: E402
from solver.fields import BED_X, CELL_FIELDS, NODE_FIELDS, SURFACE_HEIGHT  # noqa: E402
from solver.io.archive import scenario_of, snapshot_meshes  # noqa: E402
from study.sampling import final_surface, nearest_state, vertical_profile  # noqa: E402
from study.selection import scenario_label  # noqa: E402

#: How each field is coloured: colour map and scale ("linear", "log", "diverging").
STYLE = {
    "speed": ("viridis", "linear"), "velocity_x": ("RdBu_r", "diverging"), "velocity_y": ("RdBu_r", "diverging"),
    "pressure": ("cividis", "linear"), "viscosity": ("magma", "log"), "strain_rate_norm": ("inferno", "log"),
    "inertial_number": ("plasma", "log"), "friction_coefficient": ("viridis", "linear"),
    "yield_function": ("RdBu_r", "diverging"), "stress_norm": ("cividis", "linear"),
    "yield_limit": ("cividis", "linear"), "material_x": ("twilight", "linear"), "material_y": ("twilight", "linear"),
}
SYMBOL = {"speed": "|u|", "velocity_x": "u_x", "velocity_y": "u_y", "pressure": "p", "viscosity": "eta",
          "strain_rate_norm": "||D||", "inertial_number": "I", "friction_coefficient": "mu(I)",
          "yield_function": "F = ||sigma'|| - kappa", "stress_norm": "||sigma'||", "yield_limit": "kappa",
          "material_x": "initial x", "material_y": "initial y"}


def save(fig, path, dpi):
    """Save atomically (``path.part.png`` then rename)."""
    try:
        with atomic_output(path, ".part.png") as partial:
            fig.savefig(partial, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)


def field_spec(name):
    """(location, units, label) of a stored field."""
    if name in NODE_FIELDS:
        return "node", NODE_FIELDS[name].units, f"{SYMBOL[name]} ({NODE_FIELDS[name].units})"
    return "face", CELL_FIELDS[name].units, f"{SYMBOL[name]} ({CELL_FIELDS[name].units})"


def at_times(ds, times):
    """The stored states nearest to ``times`` (None: the final state), each as (snapshot, label)."""
    snaps = snapshot_meshes(ds)
    stored = np.array([s["time"] for s in snaps])
    end = stored[-1]
    out, used = [], set()
    for t in times:
        k = nearest_state(stored, t)
        past_end = t is None or (t >= end - 1e-9 and abs(t - end) > 1e-3)
        label = f"t = {stored[k]:.2f} s" + (" (end of run)" if past_end else "")
        if k not in used:      # a run at rest before a requested time shows its final state once
            used.add(k)
            out.append((snaps[k], label))
    return out


def _triangulation(snap):
    return Triangulation(snap["x"], snap["y"], snap["triangles"])


def _norm(name, values):
    _, scale = STYLE.get(name, ("viridis", "linear"))
    finite = values[np.isfinite(values)]
    if scale == "log":
        positive = finite[finite > 0]
        hi = np.percentile(positive, 99.5) if positive.size else 1.0
        return LogNorm(vmin=max(hi * 1e-3, positive.min() if positive.size else 1e-3), vmax=hi)
    if scale == "diverging":
        bound = max(np.percentile(np.abs(finite), 99.5), 1e-12)
        return TwoSlopeNorm(vmin=-bound, vcenter=0.0, vmax=bound)
    return Normalize(vmin=np.percentile(finite, 0.5), vmax=np.percentile(finite, 99.5))


def outline(ax, snap, **style):
    """The boundary of the mass at one time."""
    points = np.column_stack([snap["x"], snap["y"]])
    segments = points[snap["boundary_edges"]]
    ax.add_collection(LineCollection(segments, **{"colors": "k", "linewidths": 0.6, **style}))


def draw_field(ax, snap, name, norm):
    """One field on the mesh of one state; returns the mappable for a colour bar."""
    location, _, _ = field_spec(name)
    tri = _triangulation(snap)
    cmap = STYLE.get(name, ("viridis",))[0]
    values = snap[location][name]
    # I is infinite where p = 0 and a log scale has no zero: show them at the ends of the scale, not as holes
    values = np.clip(np.nan_to_num(values, nan=norm.vmin, posinf=norm.vmax, neginf=norm.vmin), norm.vmin, norm.vmax)
    if location == "node":
        artist = ax.tripcolor(tri, values, shading="gouraud", cmap=cmap, norm=norm)
    else:
        artist = ax.tripcolor(tri, facecolors=values, cmap=cmap, norm=norm)
    outline(ax, snap)
    return artist


def _frame(ax, x_max, h0, label=None):
    ax.set_xlim(0, x_max)
    ax.set_ylim(0, 1.08 * h0)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    if label:
        ax.text(0.99, 0.92, label, transform=ax.transAxes, ha="right", va="top", fontsize=8)


def _extent(states, scenario):
    return 1.05 * max(max(s["x"].max() for s, _ in states), scenario.r0)


def fields_figure(ds, names, times, title, path, dpi=150):
    """Rows: times; columns: fields.  One colour scale per field over all times."""
    scenario = scenario_of(ds)
    states = at_times(ds, times)
    x_max = _extent(states, scenario)
    width = min(16, 2.0 + 7.5 * len(names) * x_max / 0.6)
    height_row = max(1.2, width / len(names) * 1.08 * scenario.h0 / x_max + 0.35)
    fig, axes = plt.subplots(len(states), len(names), figsize=(width, height_row * len(states) + 0.8),
                             squeeze=False, sharex=True, sharey=True, layout="constrained")
    for j, name in enumerate(names):
        location = field_spec(name)[0]
        values = np.concatenate([s[location][name] for s, _ in states])
        norm = _norm(name, values)
        for i, (snap, label) in enumerate(states):
            artist = draw_field(axes[i, j], snap, name, norm)
            _frame(axes[i, j], x_max, scenario.h0, label)
        fig.colorbar(artist, ax=axes[:, j], label=field_spec(name)[2], shrink=0.9, fraction=0.04, pad=0.01)
        axes[-1, j].set_xlabel(f"x ({BED_X.units})")
    for i in range(len(states)):
        axes[i, 0].set_ylabel(f"y ({BED_X.units})", fontsize=8)
    fig.suptitle(f"{title}\n{scenario.name}: {scenario_label(scenario)}, theta = {scenario.theta:g} deg", fontsize=10)
    save(fig, path, dpi)


def comparison_figure(reference, other, times, title, path, zoom=True, dpi=150):
    """Rows: times.  The reference run filled light grey, the other as a blue mesh; optional front zoom."""
    s_ref, s_other = scenario_of(reference), scenario_of(other)
    pairs, seen = [], set()
    for t in times:
        (a, label_a), = at_times(reference, [t])
        (b, label_b), = at_times(other, [t])
        key = (a["time"], b["time"])
        if key not in seen:
            seen.add(key)
            pairs.append(((a, label_a), (b, label_b)))
    ref_states, other_states = [p[0] for p in pairs], [p[1] for p in pairs]
    x_max = max(_extent(ref_states, s_ref), _extent(other_states, s_other))
    ncols = 2 if zoom else 1
    fig, axes = plt.subplots(len(pairs), ncols, figsize=(12 if zoom else 9, 1.0 + 1.6 * len(pairs)), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 1] if zoom else [1]})
    for i, ((a, label_a), (b, label_b)) in enumerate(zip(ref_states, other_states)):
        for j in range(ncols):
            ax = axes[i, j]
            points = np.column_stack([a["x"], a["y"]])
            loop = a["boundary_edges"][:, 0]
            ax.add_patch(Polygon(points[loop], closed=True, facecolor="0.8", edgecolor="0.45", lw=0.8))
            ax.triplot(_triangulation(b), color="tab:blue", lw=0.25)
            outline(ax, b, colors="tab:blue", linewidths=0.9)
            if j == 0:
                _frame(ax, x_max, s_ref.h0, label_a if label_a == label_b else f"{label_a} / {label_b}")
            else:
                front = max(a["x"].max(), b["x"].max())
                ax.set_xlim(front - 0.08, front + 0.01)
                ax.set_ylim(0, 0.03)
                ax.set_aspect("equal")
                ax.tick_params(labelsize=7)
                ax.set_title("front", fontsize=8)
        axes[i, 0].set_ylabel(f"y ({BED_X.units})", fontsize=8)
    axes[-1, 0].set_xlabel(f"x ({BED_X.units})")
    handles = [Polygon([[0, 0]], facecolor="0.8", edgecolor="0.45"),
               Polygon([[0, 0]], facecolor="none", edgecolor="tab:blue")]
    fig.legend(handles, [f"{s_ref.name}: {scenario_label(s_ref)}", f"{s_other.name}: {scenario_label(s_other)}"],
               loc="lower center", ncol=2, fontsize=8, frameon=False, bbox_to_anchor=(0.5, -0.02))
    fig.suptitle(f"{title} (theta = {s_ref.theta:g} deg)", fontsize=10)
    fig.tight_layout(rect=(0, 0.03, 1, 0.97))
    save(fig, path, dpi)


def profiles_figure(ds, name, xs, times, title, path, dpi=150):
    """Rows: times.  The field in colour, and its vertical profiles at ``xs`` drawn as offsets from x."""
    scenario = scenario_of(ds)
    states = at_times(ds, times)
    x_max = _extent(states, scenario)
    values = np.concatenate([s["node"][name] for s, _ in states])
    norm = _norm(name, values)
    scale = 0.04 / max(np.nanmax(np.abs(values)), 1e-12)      # metres of offset per m/s
    fig, axes = plt.subplots(len(states), 1, figsize=(11, 1.0 + 1.7 * len(states)), squeeze=False, sharex=True,
                             layout="constrained")
    for ax, (snap, label) in zip(axes[:, 0], states):
        artist = draw_field(ax, snap, name, norm)
        for x in xs:
            y, v = vertical_profile(snap, name, x)
            inside = np.isfinite(v)
            if not inside.any():
                continue
            ax.plot([x, x], [0, y[inside].max()], color="0.3", lw=0.5, ls=":")
            ax.plot(x + scale * v[inside], y[inside], color="magenta", lw=1.2)
        _frame(ax, x_max, scenario.h0, label)
        ax.set_ylabel(f"y ({BED_X.units})", fontsize=8)
    axes[-1, 0].set_xlabel(f"x ({BED_X.units}); profiles at x = " + ", ".join(f"{x:g}" for x in xs)
                           + f" m, offset {scale * 1.0:.3f} m per m/s")
    fig.colorbar(artist, ax=axes[:, 0], label=field_spec(name)[2], shrink=0.9, fraction=0.03, pad=0.01)
    fig.suptitle(f"{title}\n{scenario.name}: {scenario_label(scenario)}, theta = {scenario.theta:g} deg", fontsize=10)
    save(fig, path, dpi)


def layers_figure(ds, times, title, path, layers=7, dpi=150):
    """Initially horizontal (left) and vertical (right) material layers, from the material coordinates."""
    scenario = scenario_of(ds)
    states = at_times(ds, times)
    x_max = _extent(states, scenario)
    fig, axes = plt.subplots(len(states), 2, figsize=(13, 1.0 + 1.5 * len(states)), squeeze=False, sharey=True)
    for i, (snap, label) in enumerate(states):
        for j, (name, top) in enumerate((("material_y", scenario.h0), ("material_x", scenario.r0))):
            ax = axes[i, j]
            tri = _triangulation(snap)
            band = np.floor(np.clip(snap["node"][name], 0, top * (1 - 1e-9)) / top * layers)
            ax.tripcolor(tri, band, shading="gouraud", cmap="tab20c", vmin=0, vmax=19)
            ax.tricontour(tri, snap["node"][name], levels=np.linspace(0, top, layers + 1)[1:-1], colors="k",
                          linewidths=0.5)
            outline(ax, snap)
            _frame(ax, x_max, scenario.h0, label)
    axes[0, 0].set_title(f"initially horizontal layers (every {scenario.h0 / layers * 100:.1f} cm of initial y)",
                         fontsize=9)
    axes[0, 1].set_title(f"initially vertical layers (every {scenario.r0 / layers * 100:.1f} cm of initial x)",
                         fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel(f"x ({BED_X.units})")
    fig.suptitle(f"{title}\n{scenario.name}: {scenario_label(scenario)}, theta = {scenario.theta:g} deg", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    save(fig, path, dpi)


def setup_figure(scenarios, title, path, dpi=150):
    """Figure 1: the initial column, the gate, the inclined bed and the measured quantities, per slope."""
    fig, axes = plt.subplots(1, len(scenarios), figsize=(6.5 * len(scenarios), 3.6), squeeze=False)
    for ax, s in zip(axes[0], scenarios):
        theta = math.radians(s.theta)
        rotate = np.array([[math.cos(theta), math.sin(theta)], [-math.sin(theta), math.cos(theta)]])
        def world(points):
            return np.asarray(points) @ rotate.T
        length = min(s.bed_length, 3.5 * s.r0)
        ax.plot(*world([[0, 0], [length, 0]]).T, color="k", lw=2)
        ax.plot(*world([[0, 0], [0, 1.5 * s.h0]]).T, color="k", lw=2)
        ax.add_patch(Polygon(world([[0, 0], [s.r0, 0], [s.r0, s.h0], [0, s.h0]]), facecolor="0.8", edgecolor="0.4"))
        if s.gate:
            ax.plot(*world([[s.r0, 0.0], [s.r0, 1.4 * s.h0]]).T, color="tab:red", lw=3)
            ax.annotate(f"gate lifted at V_b = {s.gate_speed:g} m/s", world([s.r0, 1.4 * s.h0]), fontsize=8,
                        color="tab:red", xytext=(5, 5), textcoords="offset points")
        deposit = world([[0, 0], [0, 0.7 * s.h0], [s.r0, 0.45 * s.h0], [2.2 * s.r0, 0.0]])
        ax.plot(*deposit.T, color="tab:blue", ls="--", lw=1)
        ax.annotate("", world([2.2 * s.r0, -0.03]), world([s.r0, -0.03]), arrowprops=dict(arrowstyle="<->"))
        ax.text(*world([1.6 * s.r0, -0.05]), "r_f", ha="center", va="top", fontsize=9)
        ax.annotate("", world([-0.02, 0.7 * s.h0]), world([-0.02, 0.0]), arrowprops=dict(arrowstyle="<->",
                                                                                        color="tab:blue"))
        ax.text(*world([-0.03, 0.35 * s.h0]), "h_f", ha="right", fontsize=9, color="tab:blue")
        ax.text(*world([0.5 * s.r0, 0.5 * s.h0]), f"h0 = {s.h0:g} m\nr0 = {s.r0:g} m", ha="center", va="center",
                fontsize=8)
        bed = "adherence" if s.bed == "adherence" else f"mu_b = {s.mu_b:g}"
        ax.text(*world([2.6 * s.r0, 0.01]), f"bed: {bed}", fontsize=8, rotation=-s.theta)
        ax.text(*world([0.01, 1.3 * s.h0]), f"upper wall: mu_w = {s.mu_w:g}", fontsize=8)
        ax.set_title(f"theta = {s.theta:g} deg ({s.name})", fontsize=9)
        ax.set_aspect("equal")
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    save(fig, path, dpi)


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
            x, h = final_surface(ds)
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
    fig.tight_layout()
    save(fig, path, dpi)

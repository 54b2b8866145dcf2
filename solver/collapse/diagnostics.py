"""Diagnostics of a collapse run: front stop time t_f, surface profile h(x), the metrics r_f, h_f, t_f.

The same functions serve the running simulation (:mod:`solver.collapse`)
and the post-processing of archived results (:mod:`solver.archive`), so a
metric recomputed from a NetCDF file equals the one printed by the run.
"""
from __future__ import annotations

import numpy as np

from solver.mesh import geometry
FRONT_SPEED_WINDOW = 0.02


def front_stop_time(times, front, threshold, window=FRONT_SPEED_WINDOW):
    """t_f (s): from this time on, the front's mean speed over every ``window`` (s) stays below ``threshold`` (m/s).

    The speed of window ``[t_i, t_i + window]`` is a forward difference; t_f
    is the start of the first window after the last one faster than the
    threshold.
    """
    times, front = np.asarray(times), np.asarray(front)
    if len(times) < 2:
        return float(times[-1]) if len(times) else 0.0
    lag = max(1, int(round(window / max(np.diff(times).mean(), 1e-12))))
    lag = min(lag, len(times) - 1)
    speed = (front[lag:] - front[:-lag]) / (times[lag:] - times[:-lag])
    moving = np.flatnonzero(speed > threshold)
    return float(times[moving[-1] + 1]) if len(moving) else float(times[0])


def surface_profile(mesh, x_grid):
    """Free-surface height h(x) (m): the upper envelope of the non-bed boundary edges at ``x_grid``.

    Edges count within 1 nm of their ends in x: the upper-wall nodes sit at
    x ~ 1e-22 m after moving, and h(0) must still see the wall's top.
    """
    tolerance = 1e-9
    facets = geometry.exterior_facets(mesh)
    ends = mesh.geometry.x[geometry.facet_nodes(mesh, facets), :2]
    not_bed = ~np.all(np.abs(ends[:, :, 1]) < tolerance, axis=1)
    a, b = ends[not_bed, 0], ends[not_bed, 1]
    x0, x1 = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    X = x_grid[None, :]
    inside = (X >= x0[:, None] - tolerance) & (X <= x1[:, None] + tolerance)
    s = np.clip((X - a[:, 0:1]) / np.where(b[:, 0:1] != a[:, 0:1], b[:, 0:1] - a[:, 0:1], 1.0), 0, 1)
    y = a[:, 1:2] + s * (b[:, 1:2] - a[:, 1:2])
    return np.where(inside, y, 0.0).max(axis=0, initial=0.0)


def deposit_metrics(time, front_position, wall_thickness, area, initial_area, r0, front_stop_speed):
    """r_f, h_f, t_f and the mass balance from the time series of a run.

    r_f = x_f(T) - r0 (m), h_f the thickness at the upper wall at the end
    (m), t_f from :func:`front_stop_time`, mass drift = A(T)/A(0) - 1.
    """
    time, front, area = np.asarray(time), np.asarray(front_position), np.asarray(area)
    deviation = area / initial_area - 1.0
    return dict(
        runout=float(front[-1] - r0),
        final_height=float(np.asarray(wall_thickness)[-1]),
        front_stop_time=front_stop_time(time, front, front_stop_speed),
        end_time=float(time[-1]),
        mass_drift=float(deviation[-1]),
        max_mass_deviation=float(np.abs(deviation).max()),
    )

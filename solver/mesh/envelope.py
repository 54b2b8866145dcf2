"""The free surface h(x) of a 2-D deposit as the upper envelope of its boundary edges, and the thickness
runouts read off it (numpy only: the running simulation and the post-processing of archives share it).

A boundary edge is its two ends ``((x_a, y_a), (x_b, y_b))`` (m), as an
array of shape ``(K, 2, 2)``; the bed's edges are left out by the caller.
The height of the edges at ``x`` is

.. math::

    h(x) = \\max_{e:\\ x \\in [x_a^e, x_b^e]} \\; y_a^e + \\frac{x - x_a^e}{x_b^e - x_a^e} (y_b^e - y_a^e),
    \\qquad 0 \\text{ where no edge spans } x,

the top of the material above ``x`` (an overhang's upper edge counts, its
lower edge is below it).  :func:`last_above` gives the furthest ``x`` with
``h(x) > threshold`` exactly (the edges are straight), not on a grid.
"""
from __future__ import annotations

import numpy as np

#: Edges count within 1 nm of their ends in x: upper-wall nodes sit at x ~ 1e-22 m after moving, and h(0)
#: must still see the wall's top.
X_TOLERANCE = 1e-9


def upper_envelope(ends, x_grid):
    """h(x) (m) at ``x_grid`` from the edges ``ends`` (K, 2, 2): the highest edge above each x, 0 where none."""
    ends = np.asarray(ends, dtype=float).reshape(-1, 2, 2)
    a, b = ends[:, 0], ends[:, 1]
    x0, x1 = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    X = np.asarray(x_grid, dtype=float)[None, :]
    inside = (X >= x0[:, None] - X_TOLERANCE) & (X <= x1[:, None] + X_TOLERANCE)
    s = np.clip((X - a[:, 0:1]) / np.where(b[:, 0:1] != a[:, 0:1], b[:, 0:1] - a[:, 0:1], 1.0), 0, 1)
    y = a[:, 1:2] + s * (b[:, 1:2] - a[:, 1:2])
    return np.where(inside, y, 0.0).max(axis=0, initial=0.0)


def last_above(ends, threshold):
    """The largest x (m) at which the envelope of ``ends`` is thicker than ``threshold`` (m); nan if nowhere.

    On an edge the height is linear, so the part above the threshold ends
    at its higher end's x or where it crosses the threshold; the envelope is
    above the threshold at x if and only if some edge is, so the answer is
    the largest of those ends over the edges.
    """
    ends = np.asarray(ends, dtype=float).reshape(-1, 2, 2)
    (xa, ya), (xb, yb) = ends[:, 0].T, ends[:, 1].T
    above_a, above_b = ya > threshold, yb > threshold
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing = xa + (threshold - ya) / (yb - ya) * (xb - xa)
    # both ends above: the edge's right end; one above: from that end to the crossing, whose right end is the
    # larger of the two
    right = np.where(above_a & above_b, np.maximum(xa, xb),
                     np.where(above_a, np.maximum(xa, crossing), np.where(above_b, np.maximum(xb, crossing), np.nan)))
    return float(np.nanmax(right)) if np.isfinite(right).any() else float("nan")


def polygon_surface_edges(points, kinds, bed):
    """The edges (K, 2, 2) of a closed boundary polygon (``points`` (N, 2), segment i from point i to i + 1,
    ``kinds`` (N,)) other than those of kind ``bed``."""
    points = np.asarray(points, dtype=float)
    edges = np.stack([points, np.roll(points, -1, axis=0)], axis=1)
    return edges[np.asarray(kinds) != bed]


def surface_distance(edges_a, edges_b, spacing, end=None):
    """``(int |h_a - h_b| dx, int h_b dx)`` (m2 per unit width) over ``[0, end]`` (m; default: to the further of
    the two fronts) of two free surfaces given by their edges, on a grid of ``spacing`` (m), trapezoidal rule."""
    if end is None:
        end = max(float(np.max(edges_a[..., 0], initial=0.0)), float(np.max(edges_b[..., 0], initial=0.0)))
    x = np.linspace(0.0, end, max(int(np.ceil(end / spacing)), 1) + 1)
    a, b = upper_envelope(edges_a, x), upper_envelope(edges_b, x)
    return float(np.trapz(np.abs(a - b), x)), float(np.trapz(b, x))

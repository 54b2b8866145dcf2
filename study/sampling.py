"""What the study reads off an archived run at given times and points (no matplotlib: the claims use it).

The stored state nearest a time; the final free surface h(x); a stored P1
node field at points, linear on the snapshot's own triangles, NaN outside
the mesh.  A snapshot is one entry of :func:`solver.io.archive.snapshot_meshes` (``x``,
``y``, ``triangles``, ``node``).  Each point is located by its barycentric
coordinates in every triangle (vectorised, in blocks of neighbouring points
against the triangles whose bounding box meets the block's); it belongs to the triangle
whose smallest coordinate is largest, and lies in the mesh when that
coordinate is at least ``-INSIDE``.  The value is the barycentric mean of the
triangle's node values, which is the linear interpolant of the P1 field (as
matplotlib's ``LinearTriInterpolator``, to round-off), without matplotlib.
"""
from __future__ import annotations

import numpy as np

#: A point is in a triangle when each of its barycentric coordinates is >= -INSIDE (points on edges count).
INSIDE = 1e-12
#: Points located at once: a block of points is compared with every triangle near it.
BLOCK = 256


def nearest_state(times, t):
    """Index of the stored state nearest ``t`` in ``times`` (ascending); the last one for ``t`` None or at or
    after the last time (a run at rest before ``t`` gives its final state)."""
    times = np.asarray(times)
    if t is None or t >= times[-1] - 1e-9:
        return len(times) - 1
    return int(np.argmin(np.abs(times - t)))


def final_surface(ds):
    """``(x, h)``: the free-surface height h(x) over the bed at the end of the run."""
    return ds["x"].values, ds["surface_height"].values[-1]


def last_sample_above(x, h, threshold, inclusive=False):
    """The largest sample ``x`` whose thickness ``h`` is above ``threshold`` (m; at or above it with
    ``inclusive``), NaN if none is; NaN thicknesses count as 0.  On sampled profiles (a peer's cells, our
    profile h(x)); a run's exact edges have :func:`solver.mesh.envelope.last_above`."""
    h = np.nan_to_num(np.asarray(h, dtype=float))
    thick = np.flatnonzero(h >= threshold if inclusive else h > threshold)
    return float(np.asarray(x)[thick[-1]]) if len(thick) else float("nan")


def locate(snap, x, y):
    """``(triangle, weights)`` of each point ``(x, y)``: the index of the triangle containing it (-1 outside the
    mesh) and its barycentric coordinates there, shape ``(n, 3)`` (NaN outside)."""
    px, py = (np.ravel(np.asarray(v, dtype=float)) for v in np.broadcast_arrays(x, y))
    corners = np.stack([snap["x"][snap["triangles"]], snap["y"][snap["triangles"]]], axis=-1)  # (T, 3, 2)
    origin = corners[:, 0]
    e1, e2 = corners[:, 1] - origin, corners[:, 2] - origin
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    usable = det != 0.0                                  # a degenerate triangle contains no point
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    triangle = np.full(px.size, -1)
    weights = np.full((px.size, 3), np.nan)
    order = np.lexsort((py, px))                         # blocks of nearby points meet few triangles
    for start in range(0, px.size, BLOCK):
        block = order[start:start + BLOCK]
        bx, by = px[block], py[block]
        near = np.flatnonzero(usable & (hi[:, 0] >= bx.min()) & (lo[:, 0] <= bx.max())
                              & (hi[:, 1] >= by.min()) & (lo[:, 1] <= by.max()))
        if near.size == 0:
            continue
        dx = bx[:, None] - origin[near, 0]
        dy = by[:, None] - origin[near, 1]
        l1 = (dx * e2[near, 1] - dy * e2[near, 0]) / det[near]
        l2 = (dy * e1[near, 0] - dx * e1[near, 1]) / det[near]
        l0 = 1.0 - l1 - l2
        worst = np.minimum(np.minimum(l0, l1), l2)
        best = np.argmax(worst, axis=1)
        chosen = np.flatnonzero(worst[np.arange(bx.size), best] >= -INSIDE)
        triangle[block[chosen]] = near[best[chosen]]
        weights[block[chosen]] = np.stack([l[chosen, best[chosen]] for l in (l0, l1, l2)], axis=1)
    return triangle, weights


def sample(snap, values, x, y):
    """The P1 field ``values`` (node values of ``snap``, or the name of one of its node fields) at the points
    ``(x, y)``: linear on the triangle containing each point, NaN outside the mesh; the shape of ``x``."""
    if isinstance(values, str):
        values = snap["node"][values]
    shape = np.broadcast(np.asarray(x), np.asarray(y)).shape
    triangle, weights = locate(snap, x, y)
    out = np.full(triangle.size, np.nan)
    found = triangle >= 0
    corner_values = np.asarray(values, dtype=float)[snap["triangles"][triangle[found]]]
    out[found] = np.einsum("ij,ij->i", weights[found], corner_values)
    return out.reshape(shape)


def vertical_profile(snap, name, x, samples=60):
    """A P1 node field along the vertical line at ``x`` through the mass: ``(y, values)``, NaN outside."""
    y = np.linspace(0.0, snap["y"].max(), samples)
    return y, sample(snap, name, np.full_like(y, x), y)

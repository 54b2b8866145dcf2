"""Landing of a front's overhang on the bed, and the area a remeshed boundary keeps.

On a no-slip bed a Lagrangian contact point does not move: the front
advances only when the material that overrides it reaches the bed ahead of
it (the "caterpillar" motion of a front on a rough bed).  Counter-clockwise,
a bed part ends at the contact point T and the free surface leaves it; the
*underside* of an overhang is the part of the free surface that leaves T
forward (x increasing), with air between it and the bed.

Where that air gap is thinner than the smallest mesh size h_min, the mesh
cannot resolve it and the overhang has landed: the air pocket under the
underside, from T to the last vertex within h_min of the bed, fills; the
bed runs on to the foot of that vertex, the new contact point, and the
underside vertices before it are inside the material.  A vertex of the
underside already on the bed (the tip of an air pocket enclosed by the
overhang) lands with everything between it and T, whatever the gap.
Nothing of the material is cut off.  Counted by the run (``landings``,
``landing_area``).

Where only the first underside vertex lands, the landing needs no remesh:
the contact point slides along the bed to its foot
(:func:`slide_contact_points`), which is the same polygon; the mesh's bed
facets stay bed facets.  The area a landing fills, and at a remesh what
thinning the free surface changed, is given back by moving the free-surface
vertices along their normals by one uniform offset (:func:`keep_area`;
area / free-surface length: micrometres), so landings and remeshes keep the
area of the domain.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from solver.mesh.geometry import polygon_area
from solver.mesh.tags import BED, FREE_SURFACE


class Landing(NamedTuple):
    """A boundary polygon after its overhangs landed: vertices, segment kinds, vertices landed and the area the
    landing filled (m^2)."""

    points: np.ndarray
    kinds: np.ndarray
    landed: int
    filled_area: float


def _contact_points(kinds):
    """Loop positions of the contact points: a bed segment ends there and a free-surface segment leaves."""
    return np.flatnonzero((np.roll(kinds, 1) == BED) & (kinds == FREE_SURFACE))


def _overhangs(points, kinds, mesh_size, tolerance):
    """``(shift, left_out, feet)`` of the landing of a polygon: its positions counted from its first contact
    point (``np.roll(points, -shift)``; every underside then follows its contact point in the arrays), the
    underside vertices inside the material after the landing, and ``{last landed vertex: its contact point}``."""
    contacts = _contact_points(kinds)
    if not len(contacts):
        return 0, set(), {}
    shift, n = contacts[0], len(points)
    points, kinds = np.roll(points, -shift, axis=0), np.roll(kinds, -shift)
    left_out, feet = set(), {}
    for contact in contacts - shift:
        underside = []
        j = (contact + 1) % n
        while kinds[(j - 1) % n] == FREE_SURFACE and points[j, 0] > points[(j - 1) % n, 0] and len(underside) < n:
            underside.append(j)
            j = (j + 1) % n
        reach = 0
        while reach < len(underside) and points[underside[reach], 1] <= mesh_size:
            reach += 1
        on_bed = [i for i, v in enumerate(underside) if points[v, 1] <= tolerance]
        reach = max(reach, on_bed[-1] + 1 if on_bed else 0)
        if reach:
            left_out.update(underside[:reach - 1])
            feet[underside[reach - 1]] = contact
    return shift, left_out, feet


def land_overhangs(points, kinds, mesh_size, tolerance) -> Landing:
    """Land every overhang of the counter-clockwise polygon ``points`` (n, 2) with segment ``kinds`` (n,;
    segment i from vertex i to i + 1) whose gap to the bed (y = 0) is at most ``mesh_size`` (m);
    ``tolerance``: the distance within which a vertex is on the bed.

    The pocket under the landed part of the underside is filled: the bed runs on from the contact point to the
    foot of the last landed vertex, which stays where it is (on the bed if it was there); the underside
    vertices before it are left out (inside the material now).  Nothing of the material is cut off.
    """
    points, kinds = np.array(points, dtype=float), np.array(kinds)
    shift, left_out, feet = _overhangs(points, kinds, mesh_size, tolerance)
    if not feet:
        return Landing(points, kinds, 0, 0.0)
    points_0, kinds_0 = np.roll(points, -shift, axis=0), np.roll(kinds, -shift)
    out_points, out_kinds = [], []
    for i in range(len(points_0)):
        if i in left_out:
            continue
        point = points_0[i].copy()
        if i in feet:
            out_kinds[-1] = BED
            if point[1] <= tolerance:                    # the tip of an enclosed pocket: it is the new contact
                point[1] = 0.0
            else:                                        # its foot on the bed is the new contact point
                out_points.append([point[0], 0.0])
                out_kinds.append(FREE_SURFACE)
        out_points.append(point)
        out_kinds.append(kinds_0[i])
    landed_points, landed_kinds = np.array(out_points), np.array(out_kinds)
    return Landing(landed_points, landed_kinds, len(left_out) + len(feet),
                   float(polygon_area(landed_points) - polygon_area(points_0)))


def slide_contact_points(points, kinds, mesh_size, tolerance):
    """The landing of :func:`land_overhangs` made on the polygon's own vertices, or None if it cannot be.

    Where only the first underside vertex lands (the overhang is one segment, the common case), the
    landed polygon is the given one with its contact point slid along the bed to the foot of that vertex:
    the same vertices, so a mesh can land without a remesh.  None if some overhang lands more than one
    vertex, or closes a pocket on the bed.  Returns a :class:`Landing` (its points: the given vertices).
    """
    points, kinds = np.array(points, dtype=float), np.array(kinds)
    shift, left_out, feet = _overhangs(points, kinds, mesh_size, tolerance)
    n = len(points)
    if left_out or any(points[(foot + shift) % n, 1] <= tolerance for foot in feet):
        return None
    slid = points.copy()
    for foot, contact in feet.items():
        slid[(contact + shift) % n] = [points[(foot + shift) % n, 0], 0.0]
    return Landing(slid, kinds, len(feet), float(polygon_area(slid) - polygon_area(points)))


def keep_area(points, kinds, area, sweeps=2):
    """The polygon ``points`` (counter-clockwise, segment ``kinds``) with its free-surface vertices between two
    free-surface segments moved along their normals by one uniform offset so that its area is ``area`` (m^2)."""
    points = np.array(points, dtype=float)
    free = (kinds == FREE_SURFACE) & (np.roll(kinds, 1) == FREE_SURFACE)
    if not free.any():
        return points
    for _ in range(sweeps):
        edge = np.roll(points, -1, axis=0) - points                  # segment i: vertex i -> i + 1
        normal = np.column_stack([edge[:, 1], -edge[:, 0]])          # outward for a counter-clockwise loop, |edge|
        vertex_normal = normal + np.roll(normal, 1, axis=0)
        length = np.linalg.norm(vertex_normal, axis=1)
        unit = vertex_normal / np.maximum(length, 1e-300)[:, None]
        # moving vertex v by d along unit_v changes the area by about d |vertex_normal_v| / 2
        offset = (area - polygon_area(points)) / (0.5 * length[free].sum())
        points[free] += offset * unit[free]
    np.maximum(points[:, 1], 0.0, out=points[:, 1])
    return points

"""The gate that holds the column and is lifted at the speed V_b (Section 2.4 of the paper).

Part 1 of each time step (eqs. 26-30, backward Euler): while the gate is
down, its lower edge is at ``y_b = V_b t^k`` above the bed.  The column face
``x = r0`` above that edge is a frictionless no-penetration boundary (the
GATE part of the problem's boundary conditions); below it the face is free
surface and the material flows out.  The gate is gone once its edge is above
the column (``t >= gate_lift_time``).

:class:`Gate` answers the three questions the moving domain asks of it: is
the gate down at time ``t``, where is its edge, and which boundary segments
does it cover.
"""
from __future__ import annotations

import numpy as np

from solver.mesh import geometry


class Gate:
    """The gate of a scenario: on the plane ``x = r0``, its lower edge at ``V_b t``, lifted away at
    ``gate_lift_time``.

    ``tolerance`` (m) is the distance within which a node counts as on the
    gate's plane or at its edge (the domain's boundary tolerance).
    """

    def __init__(self, scenario, tolerance):
        self.present = scenario.gate
        self.plane_x = scenario.r0
        self.speed = scenario.gate_speed
        self.lift_time = scenario.gate_lift_time
        self.column_height = scenario.h0
        self.tolerance = tolerance

    def active(self, t):
        """True if the gate still holds part of the column at time ``t``."""
        return self.present and t < self.lift_time

    def height(self, t):
        """Height (m) of the gate's lower edge above the bed at time ``t``."""
        return self.speed * t

    def recorded_height(self, t):
        """The edge's height as recorded per step: at most the column's height, 0 for a run without gate."""
        return min(self.height(t), self.column_height) if self.present else 0.0

    def covers(self, start, end, t):
        """Which segments ``start[i] -> end[i]`` (arrays (n, 2)) the gate covers at time ``t``: on its plane
        and wholly above its lower edge (none once it is lifted)."""
        if not self.active(t):
            return np.zeros(len(start), dtype=bool)
        eps = self.tolerance
        on_plane = (np.abs(start[:, 0] - self.plane_x) <= eps) & (np.abs(end[:, 0] - self.plane_x) <= eps)
        return on_plane & (np.minimum(start[:, 1], end[:, 1]) >= self.height(t) - eps)

    def covered_facets(self, mesh, t):
        """The exterior facets of ``mesh`` that the gate covers at time ``t`` (int32; none once it is lifted)."""
        if not self.active(t):
            return np.zeros(0, np.int32)
        facets = geometry.exterior_facets(mesh)
        ends = mesh.geometry.x[geometry.facet_nodes(mesh, facets), :2]
        return facets[self.covers(ends[:, 0], ends[:, 1], t)].astype(np.int32)

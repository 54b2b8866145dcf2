"""Mesh motion with the material that keeps the discrete domain's area.

The mesh is affine (straight edges) while the velocity is P2.  Moving the
vertices with ``u`` sweeps, through each boundary edge, the area of the
*linear interpolant* of ``u``; the material crosses the edge with the P2
flux ``int_e u.n ds`` (Simpson's rule with the midside value, exact for
P2), whose sum over the boundary is zero because the discrete velocity is
divergence free against constants.  Near a singular point -- the foot of
the lifted gate, where material escapes through a gap narrower than an
edge -- the two differ, and plain vertex motion loses several per cent of
the mass in a tenth of a second.

ALE only requires the boundary to move with the material's *normal*
velocity; so each boundary vertex gets a small extra displacement
``c_v m_v`` along a direction it is free to move in (the vertex normal on
the free surface, along the bed on the bed, along the wall on the wall,
none at corners), such that the boundary sweeps ``dt`` times the P2 flux:
each edge's defect is shared by its two ends.  Interior vertices move with
``u`` (Lagrangian).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


class BoundaryMotion:
    """Area-consistent motion of the boundary vertices of one mesh (topology fixed).

    Args:
        loop: boundary geometry nodes, counter-clockwise (``meshtools.boundary_loop``).
        x: node coordinates (N, 2) at set-up (to find the midside dofs).
        dof_coordinates: coordinates of the P2 velocity nodes (block indices).
        tolerance: distance below which a vertex is on the bed (y = 0) or the wall (x = 0).
    """

    def __init__(self, loop, x, dof_coordinates, tolerance):
        self.loop = np.asarray(loop)
        self.next = np.roll(self.loop, -1)
        midpoints = 0.5 * (x[self.loop] + x[self.next])
        distance, self.mid_dofs = cKDTree(dof_coordinates).query(midpoints)
        edge = np.linalg.norm(x[self.next] - x[self.loop], axis=1)
        if np.any(distance > 1e-6 * edge):
            raise ValueError("boundary edge midpoints do not match P2 nodes (is the mesh affine?)")
        self.tolerance = tolerance

    def correction(self, x, u_vertices, u_mid, dt, fixed_x=None, sweeps=3):
        """Displacements (N, 2) to add to ``dt * u`` at the boundary vertices.

        ``u_vertices`` (N, 2) are vertex velocities, ``u_mid`` the P2
        velocity at all V nodes (block indices), ``fixed_x`` a boolean mask
        of nodes whose x may not change (e.g. on the gate).  Each sweep
        compares the exact area swept by every edge (the quadrilateral
        between its old and new positions) with ``dt`` times its P2 flux, and
        corrects the difference to first order; three sweeps leave an error
        of order dt^3.
        """
        a, b = self.loop, self.next
        xa, xb = x[a], x[b]
        t = xb - xa
        length = np.linalg.norm(t, axis=1)
        normal = np.column_stack([t[:, 1], -t[:, 0]]) / length[:, None]   # outward for a CCW loop
        ua, ub, um = u_vertices[a], u_vertices[b], u_mid[self.mid_dofs]
        target = dt * length / 6.0 * np.einsum("ij,ij->i", ua + 4.0 * um + ub, normal)
        direction = self._directions(x, normal, fixed_x)
        # each edge's defect goes to its two ends in proportion to how much
        # they can sweep it (L/2 |m.n|); a vertex then moves by the sum of its
        # shares over its sweep capacity.  Local and smooth (a global
        # least-squares solve has an alternating near-null mode that grows a
        # sawtooth on the surface), and the total is corrected exactly to
        # first order.
        m_next = np.roll(direction, -1, axis=0)
        k_a = 0.5 * length * np.einsum("ij,ij->i", direction, normal)
        k_b = 0.5 * length * np.einsum("ij,ij->i", m_next, normal)
        total = np.abs(k_a) + np.abs(k_b)
        safe = total > 1e-12 * length
        weight_a = np.where(safe, np.abs(k_a) / np.where(safe, total, 1.0), 0.0)
        weight_b = np.where(safe, np.abs(k_b) / np.where(safe, total, 1.0), 0.0)
        capacity = k_a + np.roll(k_b, 1)             # vertex v: edges (v, v+1) and (v-1, v)
        movable = np.abs(capacity) > 1e-12 * np.maximum(length, np.roll(length, 1))
        c = np.zeros(len(a))
        displacement = dt * u_vertices[a]
        for _ in range(sweeps):
            d = displacement + c[:, None] * direction
            defect = target - swept_areas(xa, xb, d, np.roll(d, -1, axis=0))
            shares = defect * weight_a + np.roll(defect * weight_b, 1)
            c += np.where(movable, shares / np.where(movable, capacity, 1.0), 0.0)
        out = np.zeros_like(x)
        out[a] = c[:, None] * direction
        return out

    def _directions(self, x, normal, fixed_x):
        """Unit direction each loop vertex may move in (zero where it may not move)."""
        a = self.loop
        n_vertex = normal + np.roll(normal, 1, axis=0)     # edges (v-1, v) and (v, v+1)
        n_vertex /= np.maximum(np.linalg.norm(n_vertex, axis=1), 1e-300)[:, None]
        xv = x[a]
        on_bed = xv[:, 1] <= self.tolerance
        on_wall = xv[:, 0] <= self.tolerance
        held_x = on_wall if fixed_x is None else on_wall | fixed_x[a]
        direction = n_vertex
        direction[on_bed] = [1.0, 0.0]
        direction[held_x] = [0.0, 1.0]
        direction[on_bed & held_x] = 0.0
        return direction


def swept_areas(xa, xb, da, db):
    """Signed area swept outward by segments (xa, xb) when their ends move by (da, db).

    The quadrilateral ``xa, xb, xb + db, xa + da``, positive when a segment of
    a counter-clockwise boundary moves outward; the sum over a closed loop is
    the exact change of the enclosed area.
    """
    def cross(p, q):
        return p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]
    pa, pb = xa + da, xb + db
    return -0.5 * (cross(xa, xb) + cross(xb, pb) + cross(pb, pa) + cross(pa, xa))

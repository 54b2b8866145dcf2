"""Transfer of fields between non-matching meshes (remeshing), and evaluation of a field at points.

DOLFINx 0.5 has no interpolation between non-matching meshes: a field is
moved to a new mesh by evaluating the old function at the new space's
interpolation points (dof coordinates of Lagrange/DG spaces) with a
bounding-box tree and ``Function.eval``.  A point that falls just outside
the old domain (the new boundary is a resampled copy of the old one) is
evaluated in its closest old cell, by extrapolating that cell's
polynomial, so fields the new mesh can represent are transferred exactly.
"""
from __future__ import annotations

import dolfinx.mesh
import numpy as np
from dolfinx import geometry


class PointLocator:
    """The cells of one (fixed) mesh that contain given points, with a closest-cell fallback.

    Built once per mesh (a bounding-box tree of the cells; those of the
    closest-cell search at its first use), then asked for any number of point sets.  Points are arrays
    (N, 2) or (N, 3) of coordinates in m.  :meth:`containing_cells` finds the
    cell containing each point (DOLFINx's collision test, which accepts
    points on a cell's boundary up to round-off), or -1; :meth:`cells` puts
    the closest cell in place of -1, for the transfer of remeshing, where a
    new boundary point may lie just outside the old domain.
    :func:`solver.mesh.sampling.sample` uses the first and NaN outside.
    """

    def __init__(self, mesh):
        self.mesh = mesh
        tdim = mesh.topology.dim
        self.tree = geometry.BoundingBoxTree(mesh, tdim)
        self._boundary_trees = None    # (tree, midpoint tree) of the boundary cells, at the first miss

    def containing_cells(self, points):
        """One cell index per point (N, 2 or 3): the first cell containing it, -1 if none does."""
        pts = points_3d(points)
        candidates = geometry.compute_collisions(self.tree, pts)
        colliding = geometry.compute_colliding_cells(self.mesh, candidates, pts)
        offsets = colliding.offsets
        found = offsets[1:] > offsets[:-1]
        cells = np.full(len(pts), -1, dtype=np.int32)
        cells[found] = colliding.array[offsets[:-1][found]]
        return cells

    def cells(self, points):
        """One cell index per point (N, 2 or 3): containing it, or closest to it."""
        pts = points_3d(points)
        cells = self.containing_cells(pts)
        if np.any(cells < 0):
            missing = np.flatnonzero(cells < 0)
            tree, midpoint_tree = self._closest_cell_trees()
            cells[missing] = geometry.compute_closest_entity(tree, midpoint_tree, self.mesh, pts[missing])
        return cells

    def _closest_cell_trees(self):
        """The trees of the closest-cell search: the cells with a vertex on the boundary only.

        A point outside the domain is closest to a point of its boundary, and every cell at that distance
        has a vertex on the boundary, so the search among these cells finds what a search among all finds,
        at a fraction of the cost (the size field asks for thousands of points outside the domain).
        """
        if self._boundary_trees is None:
            mesh, tdim = self.mesh, self.mesh.topology.dim
            mesh.topology.create_connectivity(tdim - 1, tdim)
            mesh.topology.create_connectivity(0, tdim)
            facets = dolfinx.mesh.exterior_facet_indices(mesh.topology)
            vertices = dolfinx.mesh.compute_incident_entities(mesh, facets, tdim - 1, 0)
            cells = np.unique(dolfinx.mesh.compute_incident_entities(mesh, vertices, 0, tdim)).astype(np.int32)
            self._boundary_trees = (geometry.BoundingBoxTree(mesh, tdim, cells),
                                    geometry.create_midpoint_tree(mesh, tdim, cells))
        return self._boundary_trees

    def evaluate(self, function, points, cells=None):
        """Values (N, value size) of a DOLFINx function at points."""
        pts = points_3d(points)
        cells = self.cells(pts) if cells is None else cells
        return function.eval(pts, cells)


def points_3d(points):
    """Points (N, 2) or (N, 3) in m as the contiguous (N, 3) float64 array that DOLFINx's geometry takes."""
    points = np.asarray(points, dtype=np.float64)
    if points.shape[1] == 3:
        return np.ascontiguousarray(points)
    return np.ascontiguousarray(np.column_stack([points, np.zeros(len(points))]))


def transfer(old_function, new_function, locator):
    """Interpolate ``old_function`` (on the locator's mesh) into ``new_function`` (any mesh)."""
    space = new_function.function_space
    points = space.tabulate_dof_coordinates()
    values = locator.evaluate(old_function, points)
    new_function.x.array[:] = values.reshape(-1)

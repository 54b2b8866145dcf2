"""Meshes of a polygonal material domain with gmsh: the adaptive size field of Section 3, mesh sources, a watchdog.

The transfer of fields between meshes is :mod:`solver.mesh.transfer`; the
facet tags are :mod:`solver.mesh.tags`.
"""
from __future__ import annotations

import contextlib
import os
import sys
import threading
from typing import NamedTuple

import numpy as np
from mpi4py import MPI

from solver.mesh.geometry import crossing_segments


#: Wall time (s) after which a triangulation that has not returned ends the process (:func:`watchdog`).
GMSH_TIMEOUT = 600.0
#: Exit status of a process ended by :func:`watchdog`.
WATCHDOG_EXIT_STATUS = 3

class SizeField:
    """Element size h(x, y) in m on a background grid, for gmsh's size callback.

    The paper (Section 3) refines where the pressure is small and the
    velocity high (free surface, front) and coarsens in deep static zones:
    ``h = h_min + (h_max - h_min) min(p/p_ref, 1) (1 - min(|u|/u_ref, 1))``.
    """

    def __init__(self, x_grid, y_grid, values):
        self.x_grid, self.y_grid, self.values = x_grid, y_grid, values
        self.dx, self.dy = x_grid[1] - x_grid[0], y_grid[1] - y_grid[0]
        # gmsh asks for the size at every point it inserts (tens of thousands per mesh): its callback
        # works on Python floats and lists, the same arithmetic as :meth:`at` without numpy's per-call cost
        self._origin = (float(x_grid[0]), float(y_grid[0]))
        self._spacing = (float(self.dx), float(self.dy))
        self._last = (len(x_grid) - 1, len(y_grid) - 1)
        self._rows = np.asarray(values, dtype=float).tolist()

    @classmethod
    def from_fields(cls, fields, h_min, h_max, p_ref, u_ref, bounds, spacing):
        """``fields`` is a callable on points (N, 2) -> ``(pressure, speed)``, two arrays (N,) in Pa and m/s."""
        (x0, y0), (x1, y1) = bounds
        x_grid = np.arange(x0 - spacing, x1 + 2 * spacing, spacing)
        y_grid = np.arange(y0 - spacing, y1 + 2 * spacing, spacing)
        X, Y = np.meshgrid(x_grid, y_grid, indexing="ij")
        pts = np.column_stack([X.ravel(), Y.ravel()])
        pressure, speed = fields(pts)
        deep = np.clip(pressure / p_ref, 0.0, 1.0)
        still = 1.0 - np.clip(speed / u_ref, 0.0, 1.0)
        h = h_min + (h_max - h_min) * deep * still
        return cls(x_grid, y_grid, h.reshape(X.shape))

    def __call__(self, x, y):
        """h (m) at the grid node nearest to ``(x, y)`` (the edge nodes outside the grid)."""
        (x0, y0), (dx, dy), (last_i, last_j) = self._origin, self._spacing, self._last
        i, j = round((x - x0) / dx), round((y - y0) / dy)
        return self._rows[min(max(i, 0), last_i)][min(max(j, 0), last_j)]

    def gmsh_size(self, dim, tag, x, y, z, lc):
        """:meth:`__call__` with the arguments of gmsh's size callback."""
        return self(x, y)

    def at(self, points):
        i = np.clip(np.rint((points[:, 0] - self.x_grid[0]) / self.dx).astype(int), 0, len(self.x_grid) - 1)
        j = np.clip(np.rint((points[:, 1] - self.y_grid[0]) / self.dy).astype(int), 0, len(self.y_grid) - 1)
        return self.values[i, j]


def coarsen_polyline(points, size, keep_fraction=0.25):
    """Drop interior vertices of an open polyline closer than ``keep_fraction * h`` to the last kept one.

    The ends are kept.  Long segments are left to gmsh, which subdivides
    them on the chord (area preserving); only dropping a vertex changes the
    enclosed area, by the small triangle it spans.
    """
    if len(points) <= 2:
        return points
    h = size.at(points)
    kept = [0]
    for i in range(1, len(points) - 1):
        if np.linalg.norm(points[i] - points[kept[-1]]) >= keep_fraction * h[i]:
            kept.append(i)
    if len(kept) > 1 and np.linalg.norm(points[-1] - points[kept[-1]]) < keep_fraction * h[-1]:
        kept.pop()
    kept.append(len(points) - 1)
    return points[kept]


class MeshSource(NamedTuple):
    """The arrays a collapse mesh is created from (gmsh's nodes and elements, 0-based).

    Creating a mesh from the same source gives the same DOLFINx mesh, node
    and cell order included, so a checkpoint stores the source of its mesh
    instead of the reordered mesh.
    """

    x: np.ndarray                # (N, 2) node coordinates, m
    cells: np.ndarray            # (M, 3) triangles in DOLFINx's vertex order
    facets: np.ndarray           # (K, 2) tagged boundary segments
    facet_values: np.ndarray     # (K,) BED, WALL, GATE or FREE_SURFACE


def source_of_model(model):
    """The :class:`MeshSource` of the current gmsh model (a 2-D linear triangle mesh with tagged lines)."""
    from dolfinx import cpp
    from dolfinx.io import gmshio

    x = gmshio.extract_geometry(model)[:, :2]
    topologies = gmshio.extract_topology_and_markers(model)
    triangle, line = 2, 1            # gmsh element types of P1 triangles and lines
    if triangle not in topologies:
        raise ValueError("the gmsh model has no linear triangles")
    cells = np.asarray(topologies[triangle]["topology"], dtype=np.int64)
    cells = cells[:, gmshio.cell_perm_array(cpp.mesh.CellType.triangle, 3)]
    if line in topologies:
        facets = np.asarray(topologies[line]["topology"], dtype=np.int64)
        facet_values = np.asarray(topologies[line]["cell_data"], dtype=np.int32)
    else:
        facets, facet_values = np.zeros((0, 2), np.int64), np.zeros(0, np.int32)
    return MeshSource(x, cells, facets[:, gmshio.cell_perm_array(cpp.mesh.CellType.interval, 2)], facet_values)


def mesh_from_source(source: MeshSource):
    """``(mesh, facet_tags)`` of a :class:`MeshSource` (as ``gmshio.model_to_mesh`` builds them, in serial)."""
    from dolfinx import cpp
    from dolfinx.io import gmshio

    domain = gmshio.ufl_mesh(2, 2)   # gmsh type 2: P1 triangles
    mesh = gmshio.create_mesh(MPI.COMM_SELF, np.asarray(source.cells), np.asarray(source.x), domain)
    tdim = mesh.topology.dim
    entities, values = cpp.io.distribute_entity_data(mesh._mesh, tdim - 1, np.asarray(source.facets),
                                                     np.asarray(source.facet_values, dtype=np.int32))
    mesh.topology.create_connectivity(tdim - 1, tdim)
    facet_tags = gmshio.meshtags_from_entities(mesh, tdim - 1, cpp.graph.AdjacencyList_int32(entities),
                                               values.astype(np.int32))
    facet_tags.name = "Facet tags"
    return mesh, facet_tags


def read_mesh_source(path):
    """The :class:`MeshSource` of a gmsh file written by :func:`mesh_polygon`.

    Raises ``FileNotFoundError`` / ``IsADirectoryError`` naming the path, or
    :class:`~solver.errors.ParameterError` naming the file when it is not a
    gmsh mesh of linear triangles (gmsh's own exceptions do not say which file).
    """
    import gmsh

    from solver.errors import ParameterError

    if os.path.isdir(path):
        raise IsADirectoryError(f"mesh file {path} is a folder, not a gmsh file")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"mesh file {path} does not exist")
    # gmsh.merge reads anything that is not a mesh as a gmsh script, and a script can run shell commands
    # (SystemCall): only a file that begins as a mesh file does is handed to it
    with open(path, "rb") as fh:
        head = fh.read(len(MESH_HEADER))
    if head != MESH_HEADER:
        raise ParameterError(path, head, f"not a gmsh mesh file: it must begin with {MESH_HEADER.decode()!r} "
                                              "(a gmsh script is not read)")
    # dolfinx 0.5.2's gmshio.read_from_msh returns an undefined name: merge and convert here
    if not gmsh.isInitialized():
        gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("from_file")
    try:
        gmsh.merge(path)
        return source_of_model(gmsh.model)
    except Exception as err:      # gmsh raises Exception; a model without triangles ValueError or KeyError
        text = str(err).strip().splitlines()
        raise ParameterError(path, f"{os.path.getsize(path)} bytes",
                             f"not a readable gmsh mesh of triangles ({text[0] if text else type(err).__name__})"
                             ) from None
    finally:
        gmsh.model.remove()


#: How a gmsh mesh file begins (the ASCII and the binary formats alike).
MESH_HEADER = b"$MeshFormat"


def read_mesh(path):
    """``(mesh, facet_tags)`` from a gmsh file written by :func:`mesh_polygon`."""
    return mesh_from_source(read_mesh_source(path))


@contextlib.contextmanager
def watchdog(seconds, message):
    """End the process with :data:`WATCHDOG_EXIT_STATUS` and ``message`` on stderr if the block runs longer.

    A call into gmsh's library cannot be interrupted from Python (it holds
    no signal handler); it releases the interpreter lock, so a timer thread
    can end the process, which is better than a job that never returns.
    Whatever the process wrote before (its checkpoint) is kept.
    """
    def expire():
        sys.stderr.write(f"{message} (no return within {seconds:g} s); the process ends with status "
                         f"{WATCHDOG_EXIT_STATUS}\n")
        sys.stderr.flush()
        os._exit(WATCHDOG_EXIT_STATUS)

    timer = threading.Timer(seconds, expire)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def polygon_source(points, kinds, size, algorithm=6, msh_path=None, label="gmsh"):
    """Triangulate a closed polygon with gmsh; returns its :class:`MeshSource`.

    Args:
        points: (n, 2) vertices, counter-clockwise.
        kinds: (n,) facet tag of the segment from vertex i to vertex i+1
            (:data:`BED`, :data:`WALL`, :data:`GATE`, :data:`FREE_SURFACE`).
        size: a :class:`SizeField`.
        msh_path: if given, the mesh is also written there in gmsh's format
            (atomically: a partial file never has the final name).
        label: who triangulates (named if gmsh does not return within
            :data:`GMSH_TIMEOUT` s, see :func:`watchdog`).
    """
    import gmsh

    crossing = crossing_segments(points)
    if len(crossing):
        i, j = crossing[0]
        raise ValueError(f"the boundary polygon must be simple: its segments {i} (from {tuple(points[i])}) and "
                         f"{j} (from {tuple(points[j])}) meet ({len(crossing)} such pairs)")
    if not gmsh.isInitialized():
        gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("domain")
    try:
        geo = gmsh.model.geo
        tags = [geo.addPoint(x, y, 0.0, size(x, y)) for x, y in points]
        lines = [geo.addLine(tags[i], tags[(i + 1) % len(tags)]) for i in range(len(tags))]
        loop = geo.addCurveLoop(lines)
        surface = geo.addPlaneSurface([loop])
        geo.synchronize()
        for kind in np.unique(kinds):
            gmsh.model.addPhysicalGroup(1, [lines[i] for i in np.flatnonzero(kinds == kind)], int(kind))
        gmsh.model.addPhysicalGroup(2, [surface], 1)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm", algorithm)
        gmsh.model.mesh.setSizeCallback(size.gmsh_size)
        with watchdog(GMSH_TIMEOUT, f"{label}: gmsh did not triangulate the boundary ({len(points)} vertices)"):
            gmsh.model.mesh.generate(2)
        if msh_path is not None:
            partial = msh_path + ".part.msh"
            gmsh.write(partial)
            os.replace(partial, msh_path)
        return source_of_model(gmsh.model)
    finally:
        gmsh.model.remove()


def mesh_polygon(points, kinds, size, algorithm=6, msh_path=None):
    """``(mesh, facet_tags)`` of a closed polygon (arguments as :func:`polygon_source`)."""
    return mesh_from_source(polygon_source(points, kinds, size, algorithm, msh_path))

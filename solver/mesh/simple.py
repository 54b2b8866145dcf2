"""Simple meshes with tagged boundaries for verification problems and user benchmarks."""
from __future__ import annotations

import numpy as np
from dolfinx import mesh as dmesh
from mpi4py import MPI

#: Facet tags of :func:`rectangle`.
LEFT, RIGHT, BOTTOM, TOP = 1, 2, 3, 4


def rectangle(length, height, nx, ny, diagonal="crossed"):
    """Triangular mesh of ``[0, length] x [0, height]`` (m) with facet tags.

    Tags: :data:`LEFT` (x = 0), :data:`RIGHT` (x = length), :data:`BOTTOM`
    (y = 0, the bed), :data:`TOP` (y = height).  Returns ``(mesh, facet_tags)``.
    """
    msh = dmesh.create_rectangle(MPI.COMM_WORLD, [np.array([0.0, 0.0]), np.array([length, height])],
                                 [nx, ny], dmesh.CellType.triangle,
                                 diagonal=getattr(dmesh.DiagonalType, diagonal))
    fdim = msh.topology.dim - 1
    markers = [(LEFT, lambda x: np.isclose(x[0], 0.0)),
               (RIGHT, lambda x: np.isclose(x[0], length)),
               (BOTTOM, lambda x: np.isclose(x[1], 0.0)),
               (TOP, lambda x: np.isclose(x[1], height))]
    indices, values = [], []
    for tag, where in markers:
        facets = dmesh.locate_entities_boundary(msh, fdim, where)
        indices.append(facets)
        values.append(np.full(len(facets), tag, dtype=np.int32))
    indices = np.concatenate(indices)
    values = np.concatenate(values)
    # corner vertices belong to two sides, facets to one: no duplicates
    order = np.argsort(indices)
    return msh, dmesh.meshtags(msh, fdim, indices[order], values[order])

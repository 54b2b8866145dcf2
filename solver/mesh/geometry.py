"""Mesh geometry helpers for affine triangle meshes (serial): coordinates, maps, quality."""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from solver.errors import ParameterError


def vertex_to_node(mesh):
    """Map topology vertex -> geometry node (affine cells list their nodes in vertex order)."""
    tdim = mesh.topology.dim
    mesh.topology.create_connectivity(tdim, 0)
    c2v = mesh.topology.connectivity(tdim, 0)
    imap = mesh.topology.index_map(0)
    out = np.empty(imap.size_local + imap.num_ghosts, dtype=np.int64)
    out[c2v.array] = mesh.geometry.dofmap.array
    return out


def cell_nodes(mesh):
    """Geometry node indices of each triangle, shape (cells, 3)."""
    return mesh.geometry.dofmap.array.reshape(-1, 3)


def vertex_dofs(mesh, space):
    """Map geometry node -> block index of the Lagrange dof at that vertex in ``space`` (P1 or P2).

    A cell's vertex dofs come first in its dof list, in the order of its
    geometry nodes (affine cells).
    """
    nodes = cell_nodes(mesh)
    out = np.empty(len(mesh.geometry.x), dtype=np.int64)
    out[nodes] = space.dofmap.list.array.reshape(len(nodes), -1)[:, :3]
    return out


def facet_nodes(mesh, facets):
    """Geometry node indices of the two ends of each facet, shape (len(facets), 2)."""
    tdim = mesh.topology.dim
    mesh.topology.create_connectivity(tdim - 1, 0)
    f2v = mesh.topology.connectivity(tdim - 1, 0)
    return vertex_to_node(mesh)[f2v.array.reshape(-1, 2)[np.asarray(facets, dtype=np.int64)]]


def exterior_facets(mesh):
    # imported here: the module's array helpers (triangle areas) serve post-processing without DOLFINx
    from dolfinx.mesh import exterior_facet_indices

    tdim = mesh.topology.dim
    mesh.topology.create_connectivity(tdim - 1, tdim)
    return exterior_facet_indices(mesh.topology)


def facet_cells(mesh, facets):
    """The (single) cell of each exterior facet."""
    tdim = mesh.topology.dim
    mesh.topology.create_connectivity(tdim - 1, tdim)
    f2c = mesh.topology.connectivity(tdim - 1, tdim)
    return f2c.array[f2c.offsets[np.asarray(facets, dtype=np.int64)]]


def distances_to_segments(points, starts, ends, candidates=8):
    """The distance (m) from each of ``points`` (n, 2) to the nearest of the segments ``starts``-``ends``
    (m, 2 each); ``inf`` when there is no segment.

    The exact point-segment distance is taken to the ``candidates`` segments whose midpoints are nearest
    (a k-d tree): the nearest segment of a polyline whose segments are short against their distance
    apart is always among them.  All pairs would cost 100 ms per step for 600 x 800 segments.
    """
    points = np.asarray(points, dtype=float)
    starts, ends = np.asarray(starts, dtype=float), np.asarray(ends, dtype=float)
    if len(starts) == 0:
        return np.full(len(points), np.inf)
    k = min(int(candidates), len(starts))
    _, near = cKDTree(0.5 * (starts + ends)).query(points, k=k)
    near = np.asarray(near).reshape(len(points), k)
    a, d = starts[near], ends[near] - starts[near]            # (n, k, 2)
    rel = points[:, None, :] - a
    length2 = np.maximum((d ** 2).sum(axis=2), np.finfo(float).tiny)
    s = np.clip((rel * d).sum(axis=2) / length2, 0.0, 1.0)
    return np.sqrt(((rel - s[..., None] * d) ** 2).sum(axis=2)).min(axis=1)


def signed_triangle_areas(points, triangles):
    """Signed area (m^2) of each triangle of node coordinates ``points`` (N, 2) and node indices ``triangles``
    (M, 3): positive counter-clockwise."""
    c = np.asarray(points, dtype=float)[np.asarray(triangles)]
    e1, e2 = c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def signed_areas(mesh, x=None):
    """Signed area (m^2) of each triangle; ``x`` overrides the node coordinates (N, 2)."""
    return signed_triangle_areas(mesh.geometry.x[:, :2] if x is None else x, cell_nodes(mesh))


def smallest_heights(mesh, x=None):
    """The smallest altitude (m) of each triangle, ``2 |A| / longest edge``: its thickness where it is a sliver."""
    x = mesh.geometry.x[:, :2] if x is None else x
    c = x[cell_nodes(mesh)]
    longest = np.sqrt(np.max([((c[:, 1] - c[:, 0]) ** 2).sum(axis=1), ((c[:, 2] - c[:, 1]) ** 2).sum(axis=1),
                              ((c[:, 0] - c[:, 2]) ** 2).sum(axis=1)], axis=0))
    return 2.0 * np.abs(signed_areas(mesh, x)) / longest


def shape_quality(mesh, x=None):
    """Triangle quality ``4 sqrt(3) A / (l1^2 + l2^2 + l3^2)``: 1 equilateral, 0 degenerate, < 0 inverted
    (relative to the orientation of ``mesh.geometry.x``)."""
    x0 = mesh.geometry.x[:, :2]
    x = x0 if x is None else x
    c = x[cell_nodes(mesh)]
    lengths2 = ((c[:, 1] - c[:, 0]) ** 2 + (c[:, 2] - c[:, 1]) ** 2 + (c[:, 0] - c[:, 2]) ** 2).sum(axis=1)
    orientation = np.sign(signed_areas(mesh, x0))
    return 4.0 * np.sqrt(3.0) * orientation * signed_areas(mesh, x) / lengths2


def boundary_loop(mesh):
    """Ordered exterior boundary nodes of a simply connected mesh, counter-clockwise: (n,) node indices.

    Raises ValueError if the boundary is not a single closed loop (the
    material has split into pieces).
    """
    ends = facet_nodes(mesh, exterior_facets(mesh))
    successor = {}
    for a, b in ends:
        successor.setdefault(a, []).append(b)
        successor.setdefault(b, []).append(a)
    if any(len(v) != 2 for v in successor.values()):
        raise ValueError("the boundary is not a simple closed curve (a node has more than two boundary edges)")
    start = ends[0, 0]
    loop, previous, current = [start], None, start
    while True:
        a, b = successor[current]
        nxt = b if a == previous else a
        if nxt == start:
            break
        loop.append(nxt)
        previous, current = current, nxt
    if len(loop) != len(successor):
        raise ValueError(f"the boundary has several loops ({len(loop)} of {len(successor)} boundary nodes "
                         "in the first): the material has split into pieces")
    loop = np.array(loop)
    x = mesh.geometry.x[loop, :2]
    area2 = np.sum(x[:, 0] * np.roll(x[:, 1], -1) - np.roll(x[:, 0], -1) * x[:, 1])
    return loop if area2 > 0 else loop[::-1]


def polygon_area(points):
    """Area of a closed polygon (n, 2), positive if counter-clockwise."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


def crossing_segments(points, among=None):
    """Pairs ``(i, j)``, ``i < j``, of non-adjacent segments of a closed polygon (n, 2) that meet.

    Segment ``i`` runs from vertex ``i`` to vertex ``i + 1``; ``among``
    (n,) bool: only these segments are tested.  Touching counts as meeting:
    a polygon without such pairs is simple, which gmsh needs (it does not
    return on some self-intersecting boundaries).
    """
    a = np.asarray(points, dtype=np.float64)
    b = np.roll(a, -1, axis=0)
    n = len(a)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    tested = np.arange(n) if among is None else np.flatnonzero(among)
    # candidate pairs by overlapping bounding boxes: sweep over the left ends
    order = tested[np.argsort(lo[tested, 0], kind="stable")]
    stop = np.searchsorted(lo[order, 0], hi[order, 0], side="right")
    counts = np.maximum(stop - np.arange(len(order)) - 1, 0)
    first = np.repeat(np.arange(len(order)), counts)
    offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    i, j = order[first], order[first + 1 + offset]
    gap = np.abs(i - j)
    keep = (lo[i, 1] <= hi[j, 1]) & (hi[i, 1] >= lo[j, 1]) & (gap != 1) & (gap != n - 1)
    i, j = i[keep], j[keep]
    p, r = a[i], b[i] - a[i]
    q, s = a[j], b[j] - a[j]

    def side(o, d, x):
        return np.sign(d[:, 0] * (x[:, 1] - o[:, 1]) - d[:, 1] * (x[:, 0] - o[:, 0]))

    # collinear pairs (all signs zero) meet only if their boxes overlap, which they do here
    meet = (side(p, r, q) * side(p, r, q + s) <= 0) & (side(q, s, p) * side(q, s, p + r) <= 0)
    pairs = np.sort(np.column_stack([i[meet], j[meet]]), axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))] if len(pairs) else np.zeros((0, 2), dtype=int)


def axis_aligned_normal(mesh, facets, tag):
    """Outward normal of a straight, axis-aligned boundary part: (axis, sign).

    ``axis`` is 0 for a normal along x, 1 along y; ``sign`` is +1 or -1.
    Raises :class:`ParameterError` if the part is not straight and aligned
    with x or y, since its no-penetration condition is imposed on one
    velocity component.
    """
    x = mesh.geometry.x[:, :2]
    coords = x[facet_nodes(mesh, facets)]
    edge = coords[:, 1, :] - coords[:, 0, :]
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1) / np.linalg.norm(edge, axis=1)[:, None]
    # an exterior facet has one cell: orient the normal away from its midpoint
    cell_mid = x[cell_nodes(mesh)[facet_cells(mesh, facets)]].mean(axis=1)
    normal *= np.sign(np.einsum("ij,ij->i", normal, coords.mean(axis=1) - cell_mid))[:, None]
    for axis in (0, 1):
        if np.all(np.abs(normal[:, axis]) > 1.0 - 1e-10):
            signs = np.sign(normal[:, axis])
            if np.all(signs == signs[0]):
                return axis, int(signs[0])
    raise ParameterError(f"boundary_conditions[{tag}]", "no-penetration",
                         "the boundary part must be straight and aligned with x or y "
                         "(one outward normal +-e_x or +-e_y) to impose u.n = 0")

"""Facet tags of a collapse mesh: the boundary parts of the material domain (a leaf module: no imports)."""

#: Facet tags of a collapse mesh.
BED, WALL, GATE, FREE_SURFACE = 1, 2, 3, 4

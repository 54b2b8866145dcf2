"""The outputs of the post-processing scripts: checked writable before any work, with their expected sizes.

A script checks every output path first (:func:`check_outputs`), so a bad
path (a folder, /proc, a read-only or full file system) is refused in one
line naming it before an archive is read or a mesh made, instead of failing
after the work; each file is then written through
:func:`solver.atomic.atomic_output` (a temporary name, then a rename), so a
write that fails leaves nothing under the final name.
"""
from __future__ import annotations

from solver.atomic import check_output_file
from solver.collapse.outputs import column_cells

#: Upper bounds (bytes) of the outputs' sizes for the free-space check (times solver.atomic.FREE_SPACE_MARGIN):
#: a page-wide PNG, the Markdown report, a table as CSV and as NetCDF (HDF5 adds its own blocks).  Generous on
#: purpose: refusing a nearly full disk first costs less than losing the work to it.
FIGURE_BYTES = 1_000_000
REPORT_BYTES = 200_000
CSV_BYTES = 100_000
NETCDF_TABLE_BYTES = 200_000
#: bytes a triangle of the initial mesh costs in gmsh's ASCII format (its element line, half a node line, the
#: boundary lines): the default column's 1393 triangles take 57 kB, 41 bytes each
MESH_BYTES_PER_CELL = 100
MESH_OVERHEAD_BYTES = 100_000


def mesh_bytes(scenario):
    """An upper estimate of the bytes of the scenario's initial mesh (mesh_column.py): the column meshed
    everywhere at h_min (solver.collapse.outputs.column_cells)."""
    return MESH_OVERHEAD_BYTES + MESH_BYTES_PER_CELL * column_cells(scenario)


def check_outputs(outputs):
    """Check each ``{path: expected bytes}`` with :func:`solver.atomic.check_output_file`; raises
    :class:`solver.atomic.OutputPathError` (an ``OSError``) naming the first path that cannot be written."""
    for path, expected in outputs.items():
        check_output_file(path, expected)

"""A run's output paths, checked before the run starts, and the sizes its files are expected to reach.

A run may take hours; an output path it cannot write (a file where a
folder is needed, /proc, a read-only or full file system) must be found
before the first step, not when the archive is written.
:func:`check_run_outputs` creates the folders and probes each path
(:func:`solver.atomic.check_output_file`), and asks for free space against
:func:`expected_archive_bytes` and :func:`expected_checkpoint_bytes`:
upper estimates from the scenario (the column's cells at the finest size
h_min, the snapshots, the steps), not measurements.
"""
from __future__ import annotations

from solver.atomic import check_output_file, check_output_folder
from solver.fields import TIME_SERIES

#: m2 of an equilateral triangle of side h is sqrt(3)/4 h^2: cells of the column at the finest size, a bound.
CELL_AREA_FACTOR = 0.433
#: bytes a cell costs in a snapshot of the archive (3 vertex indices, vertex and cell fields), before zlib
SNAPSHOT_BYTES_PER_CELL = 400
#: bytes of an archive whatever its run (HDF5's headers of some 100 variables, the attributes): coarse runs'
#: archives are 170-250 kB
ARCHIVE_OVERHEAD_BYTES = 1_000_000
#: bytes a cell costs in a checkpoint (the mesh source, the P2/P1/DG1 fields and multipliers, uncompressed)
CHECKPOINT_BYTES_PER_CELL = 2000
#: bytes one value of a time series costs in a checkpoint's JSON (its tag and its repr)
CHECKPOINT_BYTES_PER_VALUE = 45


def column_cells(scenario):
    """An upper estimate of the cells of the column's mesh: its area over the area of a cell of side h_min."""
    return int(scenario.r0 * scenario.h0 / (CELL_AREA_FACTOR * scenario.h_min ** 2)) + 1


def steps(scenario):
    return int(scenario.t_max / scenario.dt) + 1


def expected_archive_bytes(scenario):
    """Bytes of the run's NetCDF archive, estimated from above: its snapshots (the listed times, the first and
    the last) and its time series, one value a step."""
    snapshots = len(scenario.snapshot_times) + 2
    return (ARCHIVE_OVERHEAD_BYTES + snapshots * column_cells(scenario) * SNAPSHOT_BYTES_PER_CELL
            + steps(scenario) * len(TIME_SERIES) * 8)


def expected_checkpoint_bytes(scenario):
    """Bytes of the run's checkpoint, estimated from above: the domain, the snapshots, the series so far."""
    return (column_cells(scenario) * CHECKPOINT_BYTES_PER_CELL + expected_archive_bytes(scenario)
            + steps(scenario) * len(TIME_SERIES) * CHECKPOINT_BYTES_PER_VALUE)


def check_run_outputs(scenario, archive=None, folder=None, checkpoint=None):
    """Check, before a run of ``scenario`` starts, that its outputs can be written: the ``archive`` file
    (NetCDF), the ``folder`` of the command line's three files, the ``checkpoint`` file; each with room for
    its expected size.  Raises :class:`solver.atomic.OutputPathError` naming the path."""
    if archive:
        check_output_file(archive, expected_archive_bytes(scenario))
    if folder:
        check_output_folder(folder, 2 * expected_archive_bytes(scenario))
    if checkpoint:
        check_output_file(checkpoint, expected_checkpoint_bytes(scenario))

"""One run of the study to its archive (workflow/scripts/simulate_collapse.py).

The initial mesh, if given, must be the scenario's column; the run ends in
its NetCDF archive, or, when it fails, archives what it produced as a
result (``stop_reason`` "failed: ..."); a summary line names its metrics
and the remedies it applied (:mod:`study.remedies`).
"""
from __future__ import annotations

import sys

import numpy as np

from solver.errors import ParameterError
from solver.io.archive import write_result
from study.remedies import remedy_counts, remedy_texts


def _stderr(message):
    print(message, file=sys.stderr)


def check_mesh_fits(source, scenario, path):
    """The mesh (a :class:`solver.mesh.generation.MeshSource`) must be the scenario's column [0, r0] x [0, h0]."""
    lo, hi = source.x[:, :2].min(axis=0), source.x[:, :2].max(axis=0)
    expected = np.array([scenario.r0, scenario.h0])
    if np.any(np.abs(lo) > 1e-9) or np.any(np.abs(hi - expected) > 1e-9 * max(expected)):
        raise ParameterError(path, f"[{lo[0]:g}, {hi[0]:g}] x [{lo[1]:g}, {hi[1]:g}] m",
                             f"the mesh must cover the column [0, r0 = {scenario.r0}] x [0, h0 = {scenario.h0}] m")


def initial_mesh(path, scenario):
    """The mesh source read from ``path`` (None: the run meshes its column); raises ``ParameterError`` or
    ``OSError``."""
    if not path:
        return None
    from solver.mesh.generation import read_mesh_source

    source = read_mesh_source(path)
    check_mesh_fits(source, scenario, path)
    return source


def summary(result, out):
    """One line: how the run ended, r_f, h_f, t_f, the mass drift, its cost and the remedies it applied."""
    m = result.metrics
    remedies = ", ".join(remedy_texts(remedy_counts(m), m, lambda area: f"{1e6 * area:+.2f} mm^2", named=True))
    return (f"[{result.scenario.name}] {result.stop_reason}: r_f = {m['runout']:.4f} m, h_f = {m['final_height']:.4f} m, "
            f"t_f = {m['front_stop_time']:.3f} s, mass drift = {100 * m['mass_drift']:+.3f} %, {m['steps']} steps, "
            f"{m['total_iterations']} {result.scenario.step_solver} iterations, {m['remeshes']} remeshes, remedies: {remedies}, "
            f"{m['restarts']} restarts, {m['wall_time']:.1f} s -> {out}")


def run_to_archive(simulation, out, checkpoint=None, keep_failed=False, log=_stderr):
    """Run ``simulation`` (a resumable :class:`~solver.collapse.simulation.CollapseSimulation`) and archive it at
    ``out``; the exit status of the script.

    A failed run archives what it produced as ``<out>.failed.nc`` and gives 1
    (``keep_failed``: as ``out``, and 0: a failing setting is a result); one
    that failed before its first step archives nothing.  The checkpoint is
    removed when the run ends either way, but kept if the archive cannot be
    written (a rerun resumes from it).
    """
    from solver.collapse.simulation import SimulationError, remove_checkpoint

    scenario = simulation.scenario
    try:
        result = simulation.run()
    except SimulationError as err:
        log(f"error: {err}")
        remove_checkpoint(checkpoint)
        partial = simulation.partial_result(str(err))
        if partial is None:
            log(f"[{scenario.name}] the run failed before its first step: nothing to archive")
            return 1
        path = out if keep_failed else out + ".failed.nc"
        write_result(partial, path)
        log(f"[{scenario.name}] archived the failed run up to t = {simulation.t:.4f} s -> {path}")
        return 0 if keep_failed else 1
    try:
        write_result(result, out)
    except (OSError, RuntimeError) as err:      # netCDF4 reports a full disk as RuntimeError("NetCDF: HDF error")
        kept = f"; the checkpoint {checkpoint} is kept" if checkpoint else ""
        log(f"error: {out}: the archive could not be written ({type(err).__name__}: {err}){kept}")
        return 1
    remove_checkpoint(checkpoint)
    print(summary(result, out))
    return 0

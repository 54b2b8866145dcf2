"""Run one collapse scenario from its initial mesh and archive it as NetCDF (rule simulate_collapse).

    python workflow/scripts/simulate_collapse.py --config config/config.yaml --scenario mu_i_theta0 \
        --mesh results/mu_i_theta0/initial_mesh.msh --out results/mu_i_theta0/collapse.nc

Progress goes to stderr.  The NetCDF file (CF-1.11 / UGRID-1.0, see
solver/archive.py) appears only when the run has ended.  A failed run exits
with status 1 and a message naming scenario, step, time and cause, and
archives what it produced next to the output as ``<out>.failed.nc``
(``--keep-failed``: as the output itself, exit status 0).

With ``--checkpoint PATH`` the run saves its state there every
``--checkpoint-every`` seconds; started again with the same arguments after
an interruption (SIGKILL, a lost machine), it continues from that state and
ends as the uninterrupted run would.  The checkpoint is removed when the
run ends; one of a scenario with other settings is ignored (and replaced).
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

import numpy as np  # noqa: E402

from solver.cli import Progress  # noqa: E402
from solver.io.archive import write_result  # noqa: E402
from solver.collapse.simulation import SimulationError, remove_checkpoint, resumable_simulation  # noqa: E402
from solver.errors import ParameterError  # noqa: E402
from solver.mesh.generation import read_mesh_source  # noqa: E402
from solver.collapse.config import (add_checkpoint_arguments, add_scenario_arguments, check_checkpoint_arguments,  # noqa: E402
                          scenario_from_arguments)


def check_mesh_fits(source, scenario, path):
    """The mesh (a solver.remesh.MeshSource) must be the scenario's column [0, r0] x [0, h0]."""
    lo, hi = source.x[:, :2].min(axis=0), source.x[:, :2].max(axis=0)
    expected = np.array([scenario.r0, scenario.h0])
    if np.any(np.abs(lo) > 1e-9) or np.any(np.abs(hi - expected) > 1e-9 * max(expected)):
        raise ParameterError(path, f"[{lo[0]:g}, {hi[0]:g}] x [{lo[1]:g}, {hi[1]:g}] m",
                             f"the mesh must cover the column [0, r0 = {scenario.r0}] x [0, h0 = {scenario.h0}] m")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_scenario_arguments(parser)
    parser.add_argument("--mesh", help="initial mesh (.msh from mesh_column.py); default: mesh the column here")
    parser.add_argument("--out", required=True, help="NetCDF file to write")
    parser.add_argument("--progress-every", type=float, default=10.0, help="seconds between progress lines")
    parser.add_argument("--keep-failed", action="store_true",
                        help="if the run fails, archive what it produced (stop_reason 'failed: ...') as --out and "
                             "exit 0; used by sweeps, where a failing setting is a result")
    add_checkpoint_arguments(parser)
    args = parser.parse_args(argv)
    try:
        scenario = scenario_from_arguments(args)
        check_checkpoint_arguments(args)
        initial_mesh = None
        if args.mesh:
            initial_mesh = read_mesh_source(args.mesh)
            check_mesh_fits(initial_mesh, scenario, args.mesh)
    except (ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    simulation = resumable_simulation(scenario, args.checkpoint, args.checkpoint_every,
                                      Progress(scenario, args.progress_every), initial_mesh,
                                      log=lambda message: print(message, file=sys.stderr))
    try:
        result = simulation.run()
    except SimulationError as err:
        print(f"error: {err}", file=sys.stderr)
        remove_checkpoint(args.checkpoint)
        partial = simulation.partial_result(str(err))
        if partial is None:
            print(f"[{scenario.name}] the run failed before its first step: nothing to archive", file=sys.stderr)
            return 1
        path = args.out if args.keep_failed else args.out + ".failed.nc"
        write_result(partial, path)
        print(f"[{scenario.name}] archived the failed run up to t = {simulation.t:.4f} s -> {path}", file=sys.stderr)
        return 0 if args.keep_failed else 1
    write_result(result, args.out)
    remove_checkpoint(args.checkpoint)
    m = result.metrics
    print(f"[{scenario.name}] {result.stop_reason}: r_f = {m['runout']:.4f} m, h_f = {m['final_height']:.4f} m, "
          f"t_f = {m['front_stop_time']:.3f} s, mass drift = {100 * m['mass_drift']:+.3f} %, {m['steps']} steps, "
          f"{m['total_iterations']} ALG iterations, {m['remeshes']} remeshes, remedies: {m['relaxed_retries']} relaxed "
          f"retries, {m['time_step_cuts']} time-step cuts, {m['split_moves']} split moves, {m['fold_cuts']} fold cuts "
          f"({1e6 * m['fold_cut_area']:+.2f} mm^2), {m['restarts']} restarts, {m['wall_time']:.1f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

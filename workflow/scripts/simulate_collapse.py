"""Run one collapse scenario from its initial mesh and archive it as NetCDF (rule simulate_collapse).

    python workflow/scripts/simulate_collapse.py --config config/config.yaml --scenario mu_i_theta0 \
        --mesh results/mu_i_theta0/initial_mesh.msh --out results/mu_i_theta0/collapse.nc

Progress goes to stderr.  The NetCDF file (CF-1.11 / UGRID-1.0, see
solver/archive.py) appears only when the run has ended; a failed run exits
with status 1 and a message naming scenario, step, time and cause.
"""
import argparse
import sys

import numpy as np

from solver.__main__ import Progress
from solver.archive import write_result
from solver.collapse import CollapseSimulation, SimulationError
from solver.errors import ParameterError
from solver.remesh import read_mesh
from solver.study import add_scenario_arguments, scenario_from_arguments


def check_mesh_fits(mesh, scenario, path):
    """The mesh must be the scenario's column [0, r0] x [0, h0]."""
    lo, hi = mesh.geometry.x[:, :2].min(axis=0), mesh.geometry.x[:, :2].max(axis=0)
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
                        help="if the run fails, archive what it produced (stop_reason 'failed: ...') and exit 0; "
                             "used by sweeps, where a failing setting is a result")
    args = parser.parse_args(argv)
    try:
        scenario = scenario_from_arguments(args)
        initial_mesh = None
        if args.mesh:
            initial_mesh = read_mesh(args.mesh)
            check_mesh_fits(initial_mesh[0], scenario, args.mesh)
    except (ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    simulation = CollapseSimulation(scenario, Progress(scenario, args.progress_every), initial_mesh=initial_mesh)
    try:
        result = simulation.run()
    except SimulationError as err:
        print(f"error: {err}", file=sys.stderr)
        partial = simulation.partial_result(str(err)) if args.keep_failed else None
        if partial is None:
            return 1
        write_result(partial, args.out)
        print(f"[{scenario.name}] archived the failed run up to t = {simulation.t:.4f} s -> {args.out}",
              file=sys.stderr)
        return 0
    write_result(result, args.out)
    m = result.metrics
    print(f"[{scenario.name}] {result.stop_reason}: r_f = {m['runout']:.4f} m, h_f = {m['final_height']:.4f} m, "
          f"t_f = {m['front_stop_time']:.3f} s, mass drift = {100 * m['mass_drift']:+.3f} %, {m['steps']} steps, "
          f"{m['total_iterations']} ALG iterations, {m['remeshes']} remeshes, {m['wall_time']:.1f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

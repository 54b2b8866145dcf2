"""Run one collapse scenario from its initial mesh and archive it as NetCDF (rule simulate_collapse).

    python workflow/scripts/simulate_collapse.py --config config/config.yaml --scenario mu_i_theta0 \
        --mesh results/mu_i_theta0/initial_mesh.msh --out results/mu_i_theta0/collapse.nc

Progress goes to stderr.  The NetCDF file (CF-1.11 / UGRID-1.0, see
solver/io/archive.py) appears only when the run has ended.  A failed run exits
with status 1 and a message naming scenario, step, time and cause, and
archives what it produced next to the output as ``<out>.failed.nc``
(``--keep-failed``: as the output itself, exit status 0).

With ``--checkpoint PATH`` the run saves its state there every
``--checkpoint-every`` seconds; started again with the same arguments after
an interruption (SIGKILL, a lost machine), it continues from that state and
ends as the uninterrupted run would.  The checkpoint is removed when the
run ends; one of a scenario with other settings, or one that is damaged, is
ignored with a warning (and replaced).  ``--out`` and ``--checkpoint`` are
checked writable, with room for their expected sizes, before the run starts.
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.cli import Progress  # noqa: E402
from solver.collapse.config import (add_checkpoint_arguments, add_scenario_arguments,  # noqa: E402
                                    check_checkpoint_arguments, scenario_from_arguments)
from solver.collapse.outputs import check_run_outputs  # noqa: E402
from solver.collapse.simulation import resumable_simulation  # noqa: E402
from solver.errors import ParameterError  # noqa: E402
from study.simulate import initial_mesh, run_to_archive  # noqa: E402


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
        check_run_outputs(scenario, archive=args.out, checkpoint=args.checkpoint)
        mesh = initial_mesh(args.mesh, scenario)
    except (ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    simulation = resumable_simulation(scenario, args.checkpoint, args.checkpoint_every,
                                      Progress(scenario, args.progress_every), mesh,
                                      log=lambda message: print(message, file=sys.stderr))
    return run_to_archive(simulation, args.out, args.checkpoint, args.keep_failed)


if __name__ == "__main__":
    sys.exit(main())

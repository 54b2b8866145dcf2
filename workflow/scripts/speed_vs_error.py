"""The speed-against-error table, figure and report section from the sweep's runs (rule speed_vs_error).

    python workflow/scripts/speed_vs_error.py --config config/config.yaml --csv results/speed_vs_error/table.csv \
        --nc results/speed_vs_error/table.nc --figure paper_figures/speed_vs_error.png \
        --section results/speed_vs_error/section.md results/speed_vs_error/*/collapse.nc

The sweep (cases, base settings, levels) is read from the config's
``speed_vs_error`` section (study/speed_vs_error.py); every run of it must be given.
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.errors import ParameterError  # noqa: E402
from study import error_bars, speed_vs_error, sweeps  # noqa: E402
from study.summaries import summary_main  # noqa: E402


def ladder_rows(path):
    """The rows of the ladders' table, or argparse's one-line refusal naming the file and the rule."""
    try:
        return error_bars.read_ladder_table(path)
    except ParameterError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def ladder_argument(parser):
    parser.add_argument("--ladder-table", type=ladder_rows,
                        help="the mesh ladders' table (results/mesh_ladders/table.csv): the cases with a ladder of "
                             "their name take their errors against its limit")


def main(argv=None):
    return summary_main(argv, __doc__.splitlines()[0], "speed_vs_error", sweeps.sweep_runs, speed_vs_error.summarise,
                        ladder_argument)


if __name__ == "__main__":
    sys.exit(main())

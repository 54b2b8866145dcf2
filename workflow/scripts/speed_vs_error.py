"""The speed-against-error table, figure and report section from the sweep's runs (rule speed_vs_error).

    python workflow/scripts/speed_vs_error.py --config config/config.yaml --csv results/speed_vs_error/table.csv \
        --nc results/speed_vs_error/table.nc --figure paper_figures/speed_vs_error.png \
        --section results/speed_vs_error/section.md results/speed_vs_error/*/collapse.nc

The sweep (cases, base settings, levels) is read from the config's
``speed_vs_error`` section (study/speed_vs_error.py); every run of it must be given.
"""
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from study import speed_vs_error, sweeps  # noqa: E402
from study.summaries import summary_main  # noqa: E402


def ladder_arguments(parser):
    parser.add_argument("--ladder-section-json", help="the mesh_ladders section as JSON (with --ladder-result)")
    parser.add_argument("--ladder-result", action="append", default=[],
                        help="a collapse.nc of the ladders of the sweep's cases (once per file): the cases with a "
                             "ladder of their name take their errors against its limit")


def main(argv=None):
    return summary_main(argv, __doc__.splitlines()[0], "speed_vs_error", sweeps.sweep_runs, speed_vs_error.summarise,
                        ladder_arguments)


if __name__ == "__main__":
    sys.exit(main())

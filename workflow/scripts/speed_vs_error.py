"""The speed-against-error table, figure and report section from the sweep's runs (rule speed_vs_error).

    python workflow/scripts/speed_vs_error.py --config config/config.yaml --csv results/speed_vs_error/table.csv \
        --nc results/speed_vs_error/table.nc --figure paper_figures/speed_vs_error.png \
        --section results/speed_vs_error/section.md results/speed_vs_error/*/collapse.nc

The sweep (cases, base settings, levels) is read from the config's
``speed_vs_error`` section (solver/speed.py); every run of it must be given.
"""
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from study import speed_vs_error as speed  # noqa: E402
from study.summaries import figure_link, summary_main  # noqa: E402


def summarise(args, section, membership, datasets):
    rows = speed.speed_table(datasets, section, membership)
    estimates = speed.reference_estimates(datasets, section, membership)
    speed.figure(rows, estimates, args.figure, args.dpi)
    attrs = {column: dict(long_name=long_name, units=units) for column, long_name, units in speed.ERRORS.values()}
    return (rows, speed.report_section(rows, estimates, figure_link(args)),
            "Speed against error of the collapse solver (solver/speed.py)", attrs)


def main(argv=None):
    return summary_main(argv, __doc__.splitlines()[0], "speed_vs_error", speed.sweep_runs, summarise)


if __name__ == "__main__":
    sys.exit(main())

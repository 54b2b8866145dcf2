"""Where each scenario's run is ill-posed: the table, figure and report section (rule well_posedness).

    python workflow/scripts/well_posedness.py --csv results/well_posedness/table.csv \
        --nc results/well_posedness/table.nc --figure paper_figures/well_posedness.png \
        --section results/well_posedness/section.md results/*/collapse.nc

The Hadamard condition of each run's own law at each of its stored states
(study/ill_posed_runs.py, study/well_posedness.py, docs/well_posedness.md).
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.io.archive import ArchiveError, open_results  # noqa: E402
from solver.errors import ParameterError  # noqa: E402
from study import ill_posed_runs  # noqa: E402
from study.outputs import CSV_BYTES, FIGURE_BYTES, NETCDF_TABLE_BYTES, REPORT_BYTES, check_outputs  # noqa: E402
from study.summaries import figure_link, write_summary  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="collapse.nc files of the scenarios")
    parser.add_argument("--csv", required=True)
    parser.add_argument("--nc", required=True)
    parser.add_argument("--figure", required=True)
    parser.add_argument("--section", required=True)
    parser.add_argument("--dpi", type=int, default=150)
    args = parser.parse_args(argv)
    try:
        check_outputs({args.csv: CSV_BYTES, args.nc: NETCDF_TABLE_BYTES, args.figure: FIGURE_BYTES,
                       args.section: REPORT_BYTES})
        datasets = open_results(args.results)
    except (ArchiveError, ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    rows = ill_posed_runs.summary_table(datasets)
    ill_posed_runs.figure(rows, args.figure, args.dpi)
    text = ill_posed_runs.report_section(rows, figure_link(args))
    attrs = {name: dict(long_name=long_name, units=units) for name, (long_name, units) in ill_posed_runs.COLUMNS.items()}
    write_summary(args, rows, "Where the runs are ill-posed (study/ill_posed_runs.py)", text, attrs)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

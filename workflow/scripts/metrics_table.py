"""The metrics table of all scenarios from their NetCDF results (rule metrics_table).

    python workflow/scripts/metrics_table.py --csv results/metrics.csv --nc results/metrics.nc results/*/collapse.nc

r_f, h_f, t_f and the mass balance are recomputed from each file's time
series (solver.collapse.diagnostics) and checked against the values the run
stored (study/summaries.py).
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.io.archive import ArchiveError  # noqa: E402
from study.outputs import CSV_BYTES, NETCDF_TABLE_BYTES, check_outputs  # noqa: E402
from study.summaries import metrics_table  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="collapse.nc files")
    parser.add_argument("--csv", required=True)
    parser.add_argument("--nc", required=True)
    args = parser.parse_args(argv)
    try:
        check_outputs({args.csv: CSV_BYTES, args.nc: NETCDF_TABLE_BYTES})
        text = metrics_table(args.results, args.csv, args.nc)
    except (ArchiveError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

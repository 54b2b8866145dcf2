"""The metrics table of all scenarios from their NetCDF results (rule metrics_table).

    python workflow/scripts/metrics_table.py --csv results/metrics.csv --nc results/metrics.nc results/*/collapse.nc

r_f, h_f, t_f and the mass balance are recomputed from each file's time
series (solver.diagnostics) and checked against the values the run stored.
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

import pandas as pd  # noqa: E402

from solver.io.archive import ArchiveError, metrics_dataset, metrics_row, write_atomic  # noqa: E402
from solver.fields import METRICS  # noqa: E402
from solver.atomic import atomic_output  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="collapse.nc files")
    parser.add_argument("--csv", required=True)
    parser.add_argument("--nc", required=True)
    args = parser.parse_args(argv)
    try:
        rows = [metrics_row(path) for path in args.results]
    except ArchiveError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    table = pd.DataFrame(rows)
    units = {name: f"{name} [{field.units}]" for name, field in METRICS.items()}
    with atomic_output(args.csv) as partial:
        table.to_csv(partial, index=False, float_format="%.6g")
    write_atomic(metrics_dataset(rows), args.nc)
    print(table.rename(columns=units).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())

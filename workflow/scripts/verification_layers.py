"""Velocity profiles of the three uniform layers with exact solutions, computed and plotted (rule verification_layers).

    python workflow/scripts/verification_layers.py --ny 16 --csv out.csv --png out.png

Drucker–Prager, mu(I) Bagnold and Bingham layers against their exact
profiles (study/verification_layers.py).  ``--ny`` and ``--increment-tol``
default to the config schema's ``verification`` values (32 cells, 1e-7).
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.collapse.schema import schema  # noqa: E402
from study.outputs import CSV_BYTES, FIGURE_BYTES, check_outputs  # noqa: E402
from study.verification_layers import verification  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # the defaults are the config schema's (its verification section): one owner
    defaults = schema()["properties"]["verification"]["properties"]
    parser.add_argument("--ny", type=int, default=defaults["ny"]["default"])
    parser.add_argument("--increment-tol", type=float, default=defaults["increment_tol"]["default"])
    parser.add_argument("--csv", required=True)
    parser.add_argument("--png", required=True)
    args = parser.parse_args(argv)
    try:
        check_outputs({args.csv: CSV_BYTES, args.png: FIGURE_BYTES})     # before the three solves
    except OSError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    table = verification(args.ny, args.increment_tol, args.csv, args.png)
    print(table.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())

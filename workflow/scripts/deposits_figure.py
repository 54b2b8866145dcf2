"""Final deposits h(x) of every scenario, one panel per slope (rule deposits_figure).

    python workflow/scripts/deposits_figure.py --out paper_figures/deposits.png results/*/collapse.nc
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.io.archive import ArchiveError, open_results  # noqa: E402
from study.outputs import FIGURE_BYTES, check_outputs  # noqa: E402
from study.plots import deposits_figure  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="collapse.nc files")
    parser.add_argument("--out", required=True)
    parser.add_argument("--dpi", type=int, default=150)
    args = parser.parse_args(argv)
    try:
        check_outputs({args.out: FIGURE_BYTES})
        datasets = list(open_results(args.results).values())
    except (ArchiveError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    deposits_figure(datasets, args.out, dpi=args.dpi)
    print(f"wrote {args.out} ({len(datasets)} scenarios)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

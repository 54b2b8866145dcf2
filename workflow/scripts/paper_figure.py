"""Draw one figure of the paper from archived runs (rule paper_figure).

    python workflow/scripts/paper_figure.py --figure fig06_mu_i_vs_eta1_theta0 \
        --run reference=results/mu_i_theta0/collapse.nc --run other=results/eta1_theta0/collapse.nc \
        --out paper_figures/fig06_mu_i_vs_eta1_theta0.png

The figures and the runs each needs are listed in study/figures.py.
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.io.archive import ArchiveError, open_result  # noqa: E402
from study.figures import BY_NAME, draw  # noqa: E402
from study.outputs import FIGURE_BYTES, check_outputs  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", required=True, choices=sorted(BY_NAME))
    parser.add_argument("--run", action="append", default=[], metavar="ROLE=FILE", help="a run of the figure")
    parser.add_argument("--out", required=True)
    parser.add_argument("--dpi", type=int, default=150)
    args = parser.parse_args(argv)
    figure = BY_NAME[args.figure]
    runs = dict(item.split("=", 1) for item in args.run)
    if set(runs) != set(figure.roles):
        print(f"error: --run: {args.figure} needs the roles {sorted(figure.roles)}, got {sorted(runs)}",
              file=sys.stderr)
        return 2
    try:
        check_outputs({args.out: FIGURE_BYTES})
        datasets = {role: open_result(path) for role, path in runs.items()}
    except (ArchiveError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    draw(figure, datasets, args.out, dpi=args.dpi)
    print(f"wrote {args.out} from " + ", ".join(f"{r} = {p}" for r, p in runs.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())

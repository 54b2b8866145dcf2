"""The reproduction report, claim by claim (rule reproduction_report).

    python workflow/scripts/report.py --figures paper_figures --out paper_figures/REPORT.md results/*/collapse.nc
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.io.archive import ArchiveError, open_results  # noqa: E402
from study.outputs import REPORT_BYTES, check_outputs  # noqa: E402
from solver.errors import ParameterError  # noqa: E402
from study.error_bars import read_ladder_table  # noqa: E402
from study.paper_scheme import read_peer_table  # noqa: E402
from study.report import build_report  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="collapse.nc files")
    parser.add_argument("--figures", required=True, help="folder of the figNN_*.png files")
    parser.add_argument("--out", required=True)
    parser.add_argument("--config-name", default="config")
    parser.add_argument("--section", action="append", default=[],
                        help="Markdown file appended as a section (e.g. results/speed_vs_error/section.md)")
    parser.add_argument("--paper-scheme", action="append", default=[],
                        help="a collapse.nc file of the paper's scheme (study/paper_scheme.py), once per file: the "
                             "claims get a column of its values")
    parser.add_argument("--peer-table", help="the peer table (results/peer_deposits/table.csv): evidence of the "
                                             "failing claims")
    parser.add_argument("--ladder-table", help="the mesh ladders' table (results/mesh_ladders/table.csv): the error "
                                               "bars of the scenarios' r_f")
    args = parser.parse_args(argv)
    try:
        check_outputs({args.out: REPORT_BYTES})
        datasets = open_results(args.results)
        scheme = open_results(args.paper_scheme) if args.paper_scheme else None
        peer_rows = read_peer_table(args.peer_table) if args.peer_table else None
        ladder_rows = read_ladder_table(args.ladder_table) if args.ladder_table else None
    except (ArchiveError, ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        sections = [open(path).read() for path in args.section]
    except OSError as err:
        print(f"error: --section: {err}", file=sys.stderr)
        return 2
    counts = build_report(datasets, args.figures, args.out, args.config_name, sections, scheme, peer_rows,
                          ladder_rows)
    print(f"wrote {args.out}: " + ", ".join(f"{v} {k}" for k, v in counts.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())

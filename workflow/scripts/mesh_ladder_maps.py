"""Where the flow dissipates on each ladder level, at the ladders' first stored time (rule mesh_ladder_maps).

    python workflow/scripts/mesh_ladder_maps.py --config config/config.yaml \
        --figure paper_figures/mesh_ladder_maps.png results/mesh_ladders/*/collapse.nc

The ladders (cases, sweeps, snapshot_times) are read from the config's ``mesh_ladders`` section
(study/mesh_ladders.py); any of its runs may be given (a file of another run is refused), and each case's
levels among them are drawn (study/dissipation_maps.py).
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.errors import ParameterError  # noqa: E402
from solver.io.archive import ArchiveError, open_results  # noqa: E402
from study import dissipation_maps  # noqa: E402
from study.mesh_ladders import ladder_runs  # noqa: E402
from study.outputs import FIGURE_BYTES, check_outputs  # noqa: E402
from study.summaries import read_section  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="collapse.nc files of runs of the mesh_ladders section")
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--config", help="YAML config with a mesh_ladders section")
    group.add_argument("--section-json", help="the mesh_ladders section as JSON (as Snakemake passes it)")
    parser.add_argument("--figure", required=True)
    parser.add_argument("--dpi", type=int, default=150)
    args = parser.parse_args(argv)
    try:
        check_outputs({args.figure: FIGURE_BYTES})
        section, source = read_section(args, "mesh_ladders")
        runs, membership = ladder_runs(section, source=source)
        datasets = open_results(args.results)
        foreign = sorted(set(datasets) - set(runs))
        if foreign:
            raise ParameterError("results", foreign, "are not runs of the mesh_ladders section")
        areas = dissipation_maps.figure(datasets, section, membership, args.figure, args.dpi, source)
    except (ArchiveError, ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    for case, levels in areas.items():
        print(f"{case}: the area holding half of the dissipation, coarse to fine: "
              + ", ".join(f"{area * 1e4:.1f} cm^2" for _, area in levels))
    print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

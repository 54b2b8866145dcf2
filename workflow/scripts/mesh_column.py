"""Mesh the initial column of one scenario with gmsh (rule mesh_column).

    python workflow/scripts/mesh_column.py --config config/config.yaml --scenario mu_i_theta0 --out mesh.msh
    python workflow/scripts/mesh_column.py --scenario-json '{"name": "a", "h_min": 0.01}' --out mesh.msh

The size field is the one the simulation uses at every remeshing (Section 3
of the paper): h_min where the pressure is small, h_max deep in the column.
"""
import argparse
import sys

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

import numpy as np  # noqa: E402

from solver.atomic import atomic_output  # noqa: E402
from solver.collapse.simulation import initial_column_mesh  # noqa: E402
from solver.errors import ParameterError  # noqa: E402
from solver.mesh.geometry import shape_quality  # noqa: E402
from solver.collapse.config import add_scenario_arguments, scenario_from_arguments  # noqa: E402
from study.outputs import check_outputs, mesh_bytes  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_scenario_arguments(parser)
    parser.add_argument("--out", required=True, help="gmsh file to write (.msh)")
    args = parser.parse_args(argv)
    try:
        scenario = scenario_from_arguments(args)
        check_outputs({args.out: mesh_bytes(scenario)})       # before meshing: a bad --out must not cost the mesh
    except (ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    # gmsh picks the format from the name's extension: the temporary name ends in .msh too
    with atomic_output(args.out, ".part.msh") as partial:
        mesh, tags = initial_column_mesh(scenario, msh_path=partial)
    quality = shape_quality(mesh, mesh.geometry.x[:, :2])
    print(f"[{scenario.name}] {mesh.topology.index_map(2).size_local} triangles, "
          f"{mesh.topology.index_map(0).size_local} vertices, shape quality min {quality.min():.3f} "
          f"mean {quality.mean():.3f}; boundary tags {np.unique(tags.values).tolist()} -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

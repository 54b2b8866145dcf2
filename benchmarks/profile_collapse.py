"""Profile one collapse run with cProfile and print where the time goes.

The categories separate the linear algebra (factorisation, back-substitution)
from everything else (assembly, interpolation, numpy constitutive laws,
remeshing, moving the mesh), so that the overhead around the linear solves
can be measured before and after a change.

Usage: python benchmarks/profile_collapse.py [--law constant|mu_i] [--h-min 0.0066 --h-max 0.02]
       [--dt 1e-3] [--t-max 0.3] [--accelerator none|nesterov] [--out FILE.json]
"""
import argparse
import cProfile
import json
import os
import pstats
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.atomic import write_text  # noqa: E402
from solver.collapse.scenario import Scenario  # noqa: E402
from solver.collapse.simulation import run_collapse  # noqa: E402

#: (category, substrings of "file:function" whose own time counts for it)
CATEGORIES = (
    ("factorisation", ("setUp",)),
    ("back-substitution", ("method 'solve' of 'petsc4py.PETSc.KSP'",)),
    ("rhs assembly", ("assemble_vector", "apply_lifting", "set_bc", "_cpp.fem.petsc", "assemble_matrix",
                      "mult'", "multTranspose")),
    ("DG1 interpolation", ("interpolate",)),
    ("gmsh remeshing", ("gmsh",)),
)


def categorise(stats):
    totals = {name: 0.0 for name, _ in CATEGORIES}
    totals["other"] = 0.0
    for (filename, _, function), (_, _, own_time, _, _) in stats.stats.items():
        key = f"{filename}:{function}"
        for name, patterns in CATEGORIES:
            if any(p in key for p in patterns):
                totals[name] += own_time
                break
        else:
            totals["other"] += own_time
    return totals


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", default="constant", choices=["constant", "mu_i"])
    parser.add_argument("--h-min", type=float, default=0.0066)
    parser.add_argument("--h-max", type=float, default=0.02)
    parser.add_argument("--dt", type=float, default=1e-3)
    parser.add_argument("--t-max", type=float, default=0.3)
    parser.add_argument("--accelerator", default=None)
    parser.add_argument("--min-iterations", type=int, default=None)
    parser.add_argument("--top", type=int, default=25)
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    changes = dict(name=f"profile_{args.law}", law=args.law, eta=1.0, h_min=args.h_min, h_max=args.h_max,
                   dt=args.dt, t_max=args.t_max, snapshot_times=())
    if args.accelerator is not None:
        changes["accelerator"] = args.accelerator
    if args.min_iterations is not None:
        changes["min_iterations"] = args.min_iterations
    scenario = Scenario(**changes)
    profile = cProfile.Profile()
    profile.enable()
    result = run_collapse(scenario)
    profile.disable()
    stats = pstats.Stats(profile)
    total = sum(v[2] for v in stats.stats.values())
    totals = categorise(stats)
    m = result.metrics
    print(f"{scenario.name}: {m['steps']} steps, {m['total_iterations']} iterations, {m['remeshes']} remeshes, "
          f"front {result.time_series['front_position'][-1]:.4f} m, profiled total {total:.1f} s")
    for name, value in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {name:20s} {value:8.2f} s  {100 * value / total:5.1f} %")
    stats.sort_stats("tottime").print_stats(args.top)
    if args.out:
        write_text(args.out, json.dumps(dict(scenario=scenario.as_dict(), metrics=m, total=total,
                                             categories=totals), indent=2))


if __name__ == "__main__":
    main()

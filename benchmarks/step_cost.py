"""Cost of one time step's linear algebra on the paper's initial mesh: assembly, factorisation, back-substitution,
geometry update and one ALG iteration (medians over repeats; not a test).

    python benchmarks/step_cost.py [--h-min 0.0033 --h-max 0.01] [--repeats 9] [--out results/benchmarks/step_cost.json]

It builds the collapse problem of the default scenario (the paper's column, mu(I), dt 1 ms) on its initial mesh
and times, each ``--repeats`` times: ``operator`` (assembly of the step-1 matrices and factorisation),
``geometry`` (everything ``update_geometry`` does: DG1 weights, transfer matrices, operator), ``back_substitution``
and ``iteration`` (one full ALG iteration: right-hand side, back-substitution, local steps, residuals; the
difference of solves of 11 and of 1 iterations over 10, so without the set-up of a solve, reported apart as
``solve_setup``), split into its back-substitution and the rest.  It also
prints which BLAS/LAPACK libraries the process has loaded and the factor's size.
"""
import argparse
import dataclasses
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.atomic import write_text  # noqa: E402
from solver.collapse.scenario import Scenario  # noqa: E402
from solver.collapse.simulation import CollapseSimulation  # noqa: E402


def timed(function, repeats):
    """Median and spread (min, max) in ms of ``repeats`` calls."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        function()
        times.append(1e3 * (time.perf_counter() - t0))
    return dict(median_ms=statistics.median(times), min_ms=min(times), max_ms=max(times), repeats=repeats)


def iteration_cost(problem, repeats, iterations=11):
    """The cost of one ALG iteration without the per-solve set-up, and its split.

    A solve of ``iterations`` iterations and one of a single iteration are timed alternately; their
    difference over ``iterations - 1`` is one iteration (the set-up of a solve, its monitor and the fixed
    right-hand side, cancels).  The back-substitutions' share comes from the operator's own timer.
    """
    operator, original = problem.operator, problem.settings

    def solve(n):
        problem.settings = dataclasses.replace(original, min_iterations=n, max_iterations=n, raise_on_failure=False)
        seconds = operator.linear_algebra["back_substitution_seconds"]
        t0 = time.perf_counter()
        problem.solve()
        return time.perf_counter() - t0, operator.linear_algebra["back_substitution_seconds"] - seconds

    long, short = [], []
    for _ in range(repeats):
        long.append(solve(iterations))
        short.append(solve(1))
    problem.settings = original
    per_iteration = [1e3 * (a[0] - b[0]) / (iterations - 1) for a, b in zip(long, short)]
    solve_per_iteration = [1e3 * (a[1] - b[1]) / (iterations - 1) for a, b in zip(long, short)]
    rest = [t - b for t, b in zip(per_iteration, solve_per_iteration)]
    setup = [1e3 * b[0] - t for b, t in zip(short, per_iteration)]

    def summary(values):
        return dict(median_ms=statistics.median(values), min_ms=min(values), max_ms=max(values), repeats=repeats)

    return dict(iteration=summary(per_iteration), iteration_back_substitution=summary(solve_per_iteration),
                iteration_rest=summary(rest), solve_setup=summary(setup))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--h-min", type=float, default=0.0033)
    parser.add_argument("--h-max", type=float, default=0.01)
    parser.add_argument("--law", default="mu_i", choices=["mu_i", "constant"])
    parser.add_argument("--factorisation", default="ldlt", choices=["ldlt", "lu"])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--out", default="results/benchmarks/step_cost.json")
    args = parser.parse_args(argv)
    scenario = Scenario(name="step_cost", law=args.law, eta=1.0, h_min=args.h_min, h_max=args.h_max,
                        snapshot_times=(), factorisation=args.factorisation)
    simulation = CollapseSimulation(scenario)
    simulation.step()          # one real step: a solved state, the gate set
    problem = simulation.problem
    problem.update_geometry()
    operator = problem.operator
    results = dict(
        factorisation_setting=args.factorisation, dofs=problem.num_dofs, cells=problem.mesh.topology.index_map(2).size_local,
        operator=timed(operator.assemble_and_factorise, args.repeats),
        geometry=timed(problem.update_geometry, args.repeats),
        back_substitution=timed(operator.back_substitute, 4 * args.repeats))
    results.update(iteration_cost(problem, args.repeats))
    results.update(factorisation=operator.factor_info(), blas=runtime.blas_libraries())
    text = json.dumps(results, indent=2)
    print(text)
    write_text(args.out, text + "\n")


if __name__ == "__main__":
    main()

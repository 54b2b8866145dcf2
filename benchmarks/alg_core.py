"""Benchmark of the ALG solver core (issue: solver core, section 4).

On the Drucker–Prager layer of verification test 1 (theta = 30 deg,
mu_s = 0.48, eta = 1 Pa s) with about 10^4 degrees of freedom, measure:
the time of one factorisation of the step-1 operator (MUMPS), of one
back-substitution, of one full ALG iteration (assembly of the right-hand
side, solve, interpolation, local steps, residuals), and the iterations to
converge (increment_tol 1e-6) against the augmentation parameter r.

Usage: python benchmarks/alg_core.py [--out results/benchmarks/alg_core.csv] [--nx 24 --ny 48]
Writes a CSV table and prints it as Markdown.
"""
import argparse
import dataclasses
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

import numpy as np  # noqa: E402

from solver import AlgorithmSettings, Rheology  # noqa: E402
from solver.verification import exact  # noqa: E402
from solver.verification.layers import uniform_layer_problem  # noqa: E402
from solver.atomic import write_text  # noqa: E402

RHO, G, H, THETA, ETA = 1550.0, 9.81, 0.1, 30.0, 1.0


def layer(r, nx, ny, increment_tol=1e-6, max_iterations=1000):
    return uniform_layer_problem(
        Rheology(law="constant", eta=ETA, mu_s=0.48), THETA, H, nx, ny,
        AlgorithmSettings(r=r, increment_tol=increment_tol, max_iterations=max_iterations, raise_on_failure=False),
        length=H / 2, rho=RHO, g=G)


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nx", type=int, default=17)
    parser.add_argument("--ny", type=int, default=34)
    parser.add_argument("--r", type=float, nargs="+", default=[0.1, 0.3, 1.0, 3.0, 10.0, 30.0])
    parser.add_argument("--out", default="results/benchmarks/alg_core.csv")
    args = parser.parse_args(argv)

    problem = layer(1.0, args.nx, args.ny)
    factorisation = median_time(problem.operator.assemble_and_factorise, 3)
    back_substitution = median_time(problem.operator.back_substitute, 20)
    problem.settings = dataclasses.replace(problem.settings, max_iterations=1, min_iterations=1)
    iteration = median_time(problem.solve, 20)
    rows = []
    for r in args.r:
        p = layer(r, args.nx, args.ny)
        t0 = time.perf_counter()
        result = p.solve()
        wall = time.perf_counter() - t0
        xy = p.V.tabulate_dof_coordinates()[:, :2]
        u_exact = exact.drucker_prager_layer(xy[:, 1], H, np.deg2rad(THETA), RHO, G, ETA, 0.48)
        error = np.abs(p.u.x.array.reshape(-1, 2)[:, 0] - u_exact).max() / u_exact.max()
        rows.append(dict(r=r, iterations=result.iterations, converged=result.converged,
                         wall_time_s=wall, velocity_error=error))
    import pandas as pd
    table = pd.DataFrame(rows)
    table.attrs = {}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    header = (f"# dofs={problem.num_dofs} factorisation_s={factorisation:.4g} "
              f"back_substitution_s={back_substitution:.4g} alg_iteration_s={iteration:.4g}\n")
    write_text(args.out, header + table.to_csv(index=False))
    print(f"Drucker–Prager layer, {problem.num_dofs} dofs (P2/P1), serial, MUMPS")
    print(f"- assembly + one factorisation: {factorisation * 1e3:.1f} ms")
    print(f"- one back-substitution: {back_substitution * 1e3:.2f} ms")
    print(f"- one full ALG iteration: {iteration * 1e3:.2f} ms")
    print(table.to_markdown(index=False) if hasattr(table, "to_markdown") else table.to_string(index=False))


if __name__ == "__main__":
    main()

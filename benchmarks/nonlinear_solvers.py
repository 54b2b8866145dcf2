"""Benchmark: plain ALG2 against ALG2 with Nesterov's restarted extrapolation on the same time steps of the collapse.

The collapse (theta = 0, gate, the study's numerics unless changed) is run to
each of a few times; the state there is saved, and the next step is solved
from it by each variant down to a residual tolerance.  Reported per variant:
iterations, wall time, and the difference of the answer from the plain solve
at the same tolerance (max |u - u_plain| / max |u|).  On the steady
Drucker–Prager layer the same comparison is a test
(tests/alg/test_acceleration.py).

Usage: python benchmarks/nonlinear_solvers.py [--law constant|mu_i] [--h-min 0.0033 --h-max 0.01]
       [--times 0.05 0.15 0.3] [--residual-tol 1e-3 1e-4] [--out FILE.csv]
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

from solver.collapse.simulation import CollapseSimulation  # noqa: E402
from solver.collapse.scenario import Scenario  # noqa: E402
from solver.atomic import atomic_output  # noqa: E402

VARIANTS = [("plain ALG2", dict(accelerator="none")),
            ("Nesterov (restarted)", dict(accelerator="nesterov"))]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", default="constant", choices=["constant", "mu_i"])
    parser.add_argument("--h-min", type=float, default=0.0033)
    parser.add_argument("--h-max", type=float, default=0.01)
    parser.add_argument("--times", type=float, nargs="+", default=[0.05, 0.15, 0.3])
    parser.add_argument("--residual-tol", type=float, nargs="+", default=[1e-3, 1e-4])
    parser.add_argument("--max-iterations", type=int, default=2000)
    parser.add_argument("--out", default="results/benchmarks/nonlinear_solvers.csv")
    args = parser.parse_args(argv)
    scenario = Scenario(name=f"nonlinear_{args.law}", law=args.law, eta=1.0, h_min=args.h_min, h_max=args.h_max,
                        t_max=max(args.times) + 0.01, snapshot_times=())
    simulation = CollapseSimulation(scenario)
    rows = []
    for t in sorted(args.times):
        # (a problem just rebuilt by remeshing has not been solved yet: step on to one that has)
        while simulation.t < t - 0.5 * scenario.dt or not simulation.problem.has_iterated:
            simulation.step()
        p = simulation.problem
        p.update_geometry()
        simulation.invalidate_operator()
        state = p.state()
        settings = p.settings
        for tol in args.residual_tol:
            plain_u = None
            for label, changes in VARIANTS:
                p.restore(state)
                p.settings = dataclasses.replace(settings, **changes, residual_tol=tol, min_iterations=1,
                                                 max_iterations=args.max_iterations, raise_on_failure=False)
                t0 = time.perf_counter()
                result = p.solve()
                wall = time.perf_counter() - t0
                u = p.u.x.array.copy()
                plain_u = u if plain_u is None else plain_u
                rows.append(dict(law=args.law, time=round(simulation.t, 6), residual_tol=tol, variant=label,
                                 iterations=result.iterations, converged=result.converged, restarts=result.restarts,
                                 wall_time_s=wall, ms_per_iteration=1e3 * wall / result.iterations,
                                 difference_from_plain=float(np.abs(u - plain_u).max() / np.abs(plain_u).max())))
                print(rows[-1], flush=True)
        p.restore(state)
        p.settings = settings
    import pandas as pd

    table = pd.DataFrame(rows)
    with atomic_output(args.out) as partial:
        table.to_csv(partial, index=False)
    print(table.to_markdown(index=False) if hasattr(table, "to_markdown") else table.to_string(index=False))


if __name__ == "__main__":
    main()

"""Benchmark: the paper's horizontal collapse at paper resolution (issue: collapse in time).

theta = 0, constant eta = 1 Pa s (or --law mu_i), gate at 2.3 m/s, mu_b = 0.48,
mu_w = 0.18, h_min = 3.3 mm, h_max = 1 cm, dt = 1 ms, run from release to
rest on one core.  Writes the metrics and the wall time as JSON and prints
them next to the paper's statements (Section 3.1).  Goal (issue 17): 30 s for
constant eta = 1, mu(I) at most 1.5 times that (a benchmark, never a test).

Usage: python benchmarks/collapse_paper.py [--law constant|mu_i] [--theta 0] [--min-iterations N]
       [--dt-control fixed|courant] [--step-solver alg|newton] [--residual-tol TOL] [--h-min H]
       [--out FILE.json]

The numerics are the collapse's defaults (:class:`~solver.collapse.scenario.Scenario`) unless an option
sets one.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

from solver.cli import Progress  # noqa: E402
from solver.collapse.simulation import run_collapse  # noqa: E402
from solver.collapse.scenario import Scenario  # noqa: E402
from solver.atomic import write_text  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", default="constant", choices=["constant", "mu_i"])
    parser.add_argument("--theta", type=float, default=0.0)
    # the collapse's own defaults unless given (the numerics the study runs with)
    parser.add_argument("--min-iterations", type=int, default=None)
    parser.add_argument("--dt-control", default=None, choices=["fixed", "courant"])
    parser.add_argument("--step-solver", default=None, choices=["alg", "newton"])
    parser.add_argument("--residual-tol", type=float, default=None)
    parser.add_argument("--h-min", type=float, default=None, help="m; h_max is 3 h_min (the paper's 3.3 mm / 1 cm)")
    parser.add_argument("--out", default="results/benchmarks/collapse_paper.json")
    args = parser.parse_args(argv)
    chosen = dict(min_iterations=args.min_iterations, dt_control=args.dt_control, step_solver=args.step_solver,
                  residual_tol=args.residual_tol)
    if args.h_min is not None:
        chosen.update(h_min=args.h_min, h_max=3 * args.h_min)
    scenario = Scenario(name=f"paper_{args.law}_theta{args.theta:g}", law=args.law, eta=1.0,
                        theta=args.theta, snapshot_times=(), **{k: v for k, v in chosen.items() if v is not None})
    result = run_collapse(scenario, progress=Progress(scenario, every=10.0))
    m = dict(result.metrics, stop_reason=result.stop_reason)
    out = dict(scenario=scenario.as_dict(), metrics=m)
    write_text(args.out, json.dumps(out, indent=2))
    print(f"{scenario.name}: r_f = {m['runout']:.4f} m, h_f = {m['final_height']:.4f} m, "
          f"t_f = {m['front_stop_time']:.3f} s (end {m['end_time']:.3f} s), mass drift {100 * m['mass_drift']:+.3f} %, "
          f"{m['steps']} steps, {m['total_iterations']} iterations, {m['factorisations']} factorisations, "
          f"{m['back_substitutions']} back-substitutions, {m['remeshes']} remeshes, "
          f"wall time {m['wall_time']:.1f} s, wall / (steps x (factorisation + back-substitution)) = "
          f"{m['cost_floor_ratio']:.2f} (factorisation {1e3 * m['factorisation_time']:.1f} ms, "
          f"back-substitution {1e3 * m['back_substitution_time']:.2f} ms)")
    print("paper (Section 3.1): mu(I) reaches equilibrium at t_f = 1.02 s (max |u| < 0.03 m/s at 0.76 s); "
          "constant eta = 1 gives a runout about 5 % smaller than mu(I)")


if __name__ == "__main__":
    main()

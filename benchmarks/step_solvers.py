"""Benchmark: the ALG and the Newton step solver on the same steps of the paper's collapse, residual against the
linear solves and against wall time (issue: a Newton-class step solver).

    python benchmarks/step_solvers.py [--h-min 0.0033 0.00165] [--times 0 0.2 0.44] [--law constant]
        [--residual-tol 1e-6] [--alg-iterations 5000] [--out results/benchmarks/step_solvers.csv]
        [--figure results/benchmarks/step_solvers.png]
    python benchmarks/step_solvers.py --draw TABLE.csv [TABLE.csv ...] --figure FIGURE.png   (the figure of tables)

For each h_min (h_max = 3 h_min) the collapse (the scenario's defaults, eta = 1 Pa s unless --law mu_i) is run
with the ALG; at each of ``--times`` the next step is posed (:meth:`CollapseSimulation.pose_next_step`) and
solved from the same state by each solver to ``--residual-tol`` (the ALG at most ``--alg-iterations`` iterations), then
the run goes on with the ALG.  Every entry of each solve's residual history is a row: the largest unbalanced
force per unit mass (equilibrium, yield limit, Coulomb threshold; m/s^2), the largest compatibility gap
(m/s), the linear solves so far (factorisations and back-substitutions, the ALG's one factorisation of the
step included), the seconds so far (its time included), and ``iterate``: whether the solver could return
that state (every ALG iteration; the end of each inner solve of the Newton solver, whose inner iterates
balance a problem with the multipliers fixed).  The figure draws the iterates, the Newton solver's inner
iterates faintly.  The ALG's histories have every measure at every
iteration here (the solver itself computes only those that decide).  Each solver's own rule: the ALG's gaps
against residual_tol U, the Newton solver's against residual_tol g dt (solver/alg/newton.py).
"""
import argparse
import dataclasses
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from solver import runtime  # first: thread variables, netCDF4 before dolfinx, logging

runtime.configure()

import numpy as np  # noqa: E402

from solver.alg import residuals  # noqa: E402
from solver.atomic import atomic_output  # noqa: E402
from solver.collapse.scenario import Scenario  # noqa: E402
from solver.collapse.simulation import CollapseSimulation  # noqa: E402

FORCES, GAPS = ("equilibrium", "yield_limit", "friction_threshold"), ("strain_rate_gap", "slip_gap")


def solve_step(problem, solver, tol, max_iterations):
    """Solve the posed step from its state with ``solver``; the rows of its history (the state is restored)."""
    saved, settings = problem.state(), problem.settings
    problem.set_step_solver(solver)
    problem.settings = dataclasses.replace(problem.settings, residual_tol=tol, max_iterations=max_iterations,
                                           raise_on_failure=False)
    result = problem.solve()
    problem.restore(saved)
    problem.settings = settings
    problem.set_step_solver(settings.step_solver)
    extra_solves, extra_seconds = (1, problem.operator.factorisation_time) if solver == "alg" else (0, 0.0)
    h = result.residuals
    # the iterates the solver could return: every ALG iteration; the end of each inner solve of the Newton solver
    ends = np.cumsum(result.inner_lengths) - 1 if solver == "newton" else np.arange(len(h["equilibrium"]))
    rows = []
    for i in range(len(h["equilibrium"])):
        rows.append(dict(solver=solver, entry=i, iterate=bool(np.isin(i, ends)),
                         linear_solves=int(result.linear_solves[i]) + extra_solves,
                         seconds=float(result.elapsed[i]) + extra_seconds,
                         forces=max(h[name][i] for name in FORCES), gaps=max(h[name][i] for name in GAPS),
                         **{name: h[name][i] for name in FORCES + GAPS}, converged=result.converged))
    return rows


def measure(law, h_min, times, tol, alg_iterations):
    """The rows of both solvers at the steps that start at ``times`` (s) of one run."""
    simulation = CollapseSimulation(Scenario(name="step_solvers", law=law, eta=1.0, h_min=h_min, h_max=3 * h_min,
                                             snapshot_times=(), step_solver="alg"))
    rows = []
    for time in sorted(times):
        while simulation.t < time - 0.5 * simulation.scenario.dt:
            simulation.step()
        problem, t_end, dt = simulation.pose_next_step()
        for solver, cap in (("alg", alg_iterations), ("newton", 2000)):
            for row in solve_step(problem, solver, tol, cap):
                rows.append(dict(law=law, h_min=h_min, step_start=simulation.t, dt=dt, dofs=problem.num_dofs, **row))
        last = {s: [r for r in rows if r["solver"] == s and r["step_start"] == simulation.t][-1]
                for s in ("alg", "newton")}
        print(f"h_min {h_min} t {simulation.t:.3f} ({problem.num_dofs} dofs): "
              + "; ".join(f"{s} {r['linear_solves']} solves {r['seconds']:.2f} s forces {r['forces']:.2e} "
                          f"gaps {r['gaps']:.2e} {'converged' if r['converged'] else 'not converged'}"
                          for s, r in last.items()), flush=True)
    return rows


def figure(table, path):
    """Forces against linear solves and against seconds, gaps against linear solves: one column per step."""
    from study.plots import PAGE_WIDTH, plt, save      # matplotlib with the Agg backend, the study's type sizes

    starts = sorted(table["step_start"].round(4).unique())
    fig, axes = plt.subplots(3, len(starts), figsize=(PAGE_WIDTH, 6.5), constrained_layout=True, squeeze=False)
    styles = {"alg": "C0", "newton": "C3"}
    for column, start in enumerate(starts):
        for (solver, h_min), run in table[table["step_start"].round(4) == start].groupby(["solver", "h_min"]):
            style = dict(color=styles[solver], ls="-" if h_min == table["h_min"].max() else "--", lw=1,
                         label=f"{solver}, h_min {1e3 * h_min:.3g} mm")
            iterates = run[run["iterate"]]
            if solver == "newton":
                faint = dict(color=styles[solver], lw=0.3, alpha=0.3)
                axes[0, column].semilogy(run["linear_solves"], run["forces"], **faint)
                axes[1, column].semilogy(run["seconds"], run["forces"], **faint)
            axes[0, column].semilogy(iterates["linear_solves"], iterates["forces"], **style)
            axes[1, column].semilogy(iterates["seconds"], iterates["forces"], **style)
            axes[2, column].semilogy(iterates["linear_solves"], iterates["gaps"], **style)
        axes[0, column].set_title(f"step from t = {start:g} s")
        axes[0, column].set_xscale("log")
        axes[2, column].set_xscale("log")
        axes[1, column].set_xscale("log")
        axes[2, column].set_xlabel("linear solves")
        axes[1, column].set_xlabel("wall time (s)")
    axes[0, 0].set_ylabel("largest force residual (m/s$^2$)")
    axes[1, 0].set_ylabel("largest force residual (m/s$^2$)")
    axes[2, 0].set_ylabel("largest gap (m/s)")
    axes[0, 0].legend(fontsize="small")
    save(fig, path, 150)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--h-min", type=float, nargs="+", default=[0.0033, 0.00165])
    parser.add_argument("--times", type=float, nargs="+", default=[0.0, 0.2, 0.44])
    parser.add_argument("--law", default="constant", choices=["constant", "mu_i"])
    parser.add_argument("--residual-tol", type=float, default=1e-6)
    parser.add_argument("--alg-iterations", type=int, default=5000)
    parser.add_argument("--out", default="results/benchmarks/step_solvers.csv")
    parser.add_argument("--figure", default="results/benchmarks/step_solvers.png")
    parser.add_argument("--draw", nargs="+", default=None, help="only draw the figure of these tables")
    args = parser.parse_args(argv)
    import pandas as pd

    if args.draw:
        figure(pd.concat([pd.read_csv(path) for path in args.draw], ignore_index=True), args.figure)
        return

    # every measure at every iteration of the ALG (it computes only the deciding ones otherwise)
    residuals._Measures.known = residuals._Measures.value
    rows = []
    for h_min in args.h_min:
        rows += measure(args.law, h_min, args.times, args.residual_tol, args.alg_iterations)
    table = pd.DataFrame(rows)
    with atomic_output(args.out) as partial:
        table.to_csv(partial, index=False)
    figure(table, args.figure)


if __name__ == "__main__":
    main()

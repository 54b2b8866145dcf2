"""The verification of the study: uniform layers with exact solutions, computed, tabulated and plotted.

Drucker–Prager (eq. 18, 30 deg), mu(I) Bagnold (eq. 14, 28 deg) and Bingham
(mu_s = 0, kappa0 = 200 Pa, 30 deg) layers: numerical u_x(y) at the strip's
nodes against the exact profiles of :mod:`solver.verification.exact`
(workflow/scripts/verification_layers.py, rule verification_layers).
"""
from __future__ import annotations

import numpy as np

from solver import AlgorithmSettings, Rheology
from solver.atomic import atomic_output
from solver.physics.parameters import TABLE1
from solver.verification import exact
from solver.verification.layers import uniform_layer_problem

RHO, G = TABLE1["rho"], TABLE1["g"]


def cases():
    """The three layers: name, title, slope (deg), thickness H (m), ALG r, rheology and exact u_x(y)."""
    mu_i = Rheology(law="mu_i", eta_min=1e-2)
    return [
        dict(name="drucker_prager", title="Drucker–Prager, η = 1 Pa s, θ = 30°", theta=30.0, H=0.1, r=1.0,
             rheology=Rheology(law="constant", eta=1.0, mu_s=0.48),
             exact=lambda y: exact.drucker_prager_layer(y, 0.1, np.deg2rad(30), RHO, G, 1.0, 0.48)),
        dict(name="bagnold", title="μ(I), η_min = 0.01 Pa s, θ = 28°", theta=28.0, H=0.05, r=1.0,
             rheology=mu_i,
             exact=lambda y: exact.bagnold_layer(y, 0.05, np.deg2rad(28), RHO, G, mu_i.mu_s, mu_i.mu_2,
                                                 mu_i.I0, mu_i.k)),
        dict(name="bingham", title="Bingham, κ0 = 200 Pa, η = 10 Pa s, θ = 30°", theta=30.0, H=0.1, r=10.0,
             rheology=Rheology(law="constant", eta=10.0, mu_s=0.0, kappa0=200.0),
             exact=lambda y: exact.bingham_layer(y, 0.1, np.deg2rad(30), RHO, G, 10.0, 200.0)),
    ]


def run(ny, increment_tol):
    """``(rows, profiles)``: per layer its iterations, largest relative error and wall time, and
    ``(case, y, u_x)`` along the strip's centre line."""
    rows, profiles = [], []
    for case in cases():
        problem = uniform_layer_problem(case["rheology"], case["theta"], case["H"], 2, ny,
                                        AlgorithmSettings(r=case["r"], increment_tol=increment_tol), rho=RHO, g=G)
        result = problem.solve()
        xy = problem.V.tabulate_dof_coordinates()[:, :2]
        u = problem.u.x.array.reshape(-1, 2)[:, 0]
        u_exact = case["exact"](xy[:, 1])
        rows.append(dict(case=case["name"], ny=ny, iterations=result.iterations,
                         max_relative_error=float(np.abs(u - u_exact).max() / np.abs(u_exact).max()),
                         wall_time_s=result.wall_time))
        centre = np.isclose(xy[:, 0], xy[:, 0].max() / 2)
        order = np.argsort(xy[centre, 1])
        profiles.append((case, xy[centre, 1][order], u[centre][order]))
    return rows, profiles


def plot(profiles, path, dpi=120):
    """One panel per layer: the exact profile and the numerical nodes."""
    from study.plots import PAGE_WIDTH, plt, save      # matplotlib with the Agg backend, the study's type sizes

    fig, axes = plt.subplots(1, len(profiles), figsize=(PAGE_WIDTH, 2.6), constrained_layout=True)
    for ax, (case, y, u) in zip(axes, profiles):
        y_fine = np.linspace(0, case["H"], 200)
        ax.plot(case["exact"](y_fine), y_fine, "k-", lw=1, label="exact")
        ax.plot(u, y, "o", ms=3, label="P2 nodes (ALG)")
        ax.set_xlabel("$u_x$ (m/s)")
        ax.set_ylabel("y (m)")
        ax.set_title(case["title"])
        ax.legend()
    save(fig, path, dpi)


def verification(ny, increment_tol, csv, png):
    """Compute the layers, write the table (CSV) and the figure, each atomically; returns the table."""
    import pandas as pd

    rows, profiles = run(ny, increment_tol)
    table = pd.DataFrame(rows)
    with atomic_output(csv) as partial:
        table.to_csv(partial, index=False)
    plot(profiles, png)
    return table

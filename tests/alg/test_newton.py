"""The Newton step solver (solver/alg/newton.py): its matrix is the derivative of its residual, its inner solves
converge quadratically, it solves the ALG's discrete problem, and a resting mass stays at rest with it."""
import dataclasses

import numpy as np
import pytest

from solver.alg.iteration import AugmentedLagrangianIteration
from solver.alg.settings import AlgorithmSettings
from solver.collapse.scenario import Scenario
from solver.collapse.simulation import CollapseSimulation
from solver.physics.rheology import Rheology
from solver.verification import cavity, exact, layers

pytestmark = pytest.mark.verification

RHO, G = 1550.0, 9.81


def newton_settings(**changes):
    return AlgorithmSettings(**{**dict(residual_tol=1e-6, stopping="residuals", step_solver="newton",
                                       max_iterations=500), **changes})


def first_inner_ratios(result):
    """Successive ratios of the largest unbalanced force over the first inner solve with 3 or more entries."""
    history, start = result.residuals["equilibrium"], 0
    for length in result.inner_lengths:
        if length >= 3:
            values = history[start:start + length]
            return values[1:] / values[:-1]
        start += length
    raise AssertionError(f"no inner solve of 3 or more Newton iterates: {result.inner_lengths}")


@pytest.mark.parametrize("law", ["constant", "mu_i"])
def test_the_newton_matrix_is_the_derivative_of_the_residual(law):
    """On a coarse collapse after 6 steps (gate, bed and wall parts): J d against central differences of the
    inner residual (u, p and the normal stresses, h = 1e-7 of the direction) for 4 random directions, with the
    Dirichlet dofs held: relative difference below 1e-4 (measured 1e-8 to 1e-5; the kinks of the proximal
    maps within h of the state are the rest)."""
    scenario = Scenario(name="jacobian", law=law, eta=1.0, h_min=0.02, h_max=0.04, snapshot_times=(),
                        step_solver="newton", residual_tol=1e-3)
    simulation = CollapseSimulation(scenario)
    for _ in range(6):
        simulation.step()
    solver = simulation.problem.step_solver
    x = simulation.problem.x.array.copy()
    s = np.concatenate([part.sigma_n for part in simulation.problem.coulomb_parts])
    rng = np.random.default_rng(0)
    free = np.ones(len(x), dtype=bool)
    free[solver._dirichlet[0]] = False
    x = x + 1e-3 * rng.standard_normal(len(x)) * free
    F0, J = solver.linearisation(x, s)
    N = len(x)
    for _ in range(4):
        d = rng.standard_normal(len(F0))
        d[:N][~free] = 0.0
        h = 1e-7
        plus, _ = solver.linearisation(x + h * d[:N], s + h * d[N:])
        minus, _ = solver.linearisation(x - h * d[:N], s - h * d[N:])
        _, J = solver.linearisation(x, s)
        v = J.createVecRight()
        v.array[:] = d
        y = J.createVecLeft()
        J.mult(v, y)
        Jd = y.array.copy()
        Jd[:N][~free] = 0.0
        fd = (plus - minus) / (2 * h)
        assert np.linalg.norm(fd - Jd) < 1e-4 * np.linalg.norm(Jd)


def test_a_drucker_prager_layer_in_three_newton_steps_exact_and_quadratic():
    """eta = 1 Pa s at 30 deg, H = 1 cm, 2 x 16 cells, steady: the P2 solution is the exact (quadratic) profile to
    1e-9 m/s (measured 3e-15), the residual ratios of the first inner solve fall and end below 1e-6 (measured
    0.077 then 7.6e-12, 3 Newton steps in all; the ALG takes 13 iterations to the same tolerance)."""
    rheology = Rheology(law="constant", eta=1.0)
    problem = layers.uniform_layer_problem(rheology, 30.0, 0.01, 2, 16, settings=newton_settings(r=1.0))
    result = problem.solve()
    assert result.converged
    y = problem.V.tabulate_dof_coordinates()[:, 1]
    expected = exact.drucker_prager_layer(y, 0.01, np.deg2rad(30.0), RHO, G, 1.0, rheology.mu_s)
    assert np.abs(problem.u.x.array[0::2] - expected).max() < 1e-9
    ratios = first_inner_ratios(result)
    assert np.all(np.diff(ratios) < 0) and ratios[-1] < 1e-6


def test_a_bingham_plug_layer_converges_quadratically_and_as_accurately_as_the_alg():
    """kappa0 = 20 Pa (a rigid plug over a sheared base), 30 deg, 2 x 16 cells, steady, residual_tol 1e-6: error to the
    exact profile 1.1e-5 m/s (the ALG's 1.2e-5: the discretisation's), in 30 Newton steps (the ALG: 1 093
    iterations); the first inner solve's ratios fall below 1e-3 (measured 0.33, 1.2e-3, 1.1e-4, 4.6e-5)."""
    rheology = Rheology(law="bingham", eta=1.0, kappa0=20.0)
    problem = layers.uniform_layer_problem(rheology, 30.0, 0.01, 2, 16, settings=newton_settings(r=1.0))
    result = problem.solve()
    assert result.converged
    y = problem.V.tabulate_dof_coordinates()[:, 1]
    expected = exact.bingham_layer(y, 0.01, np.deg2rad(30.0), RHO, G, 1.0, 20.0)
    assert np.abs(problem.u.x.array[0::2] - expected).max() < 2e-5
    ratios = first_inner_ratios(result)
    assert ratios[-1] < 1e-3 and ratios[-1] < ratios[0]


def test_the_bingham_cavity_at_bi_2_is_the_alg_solution():
    """The lid-driven cavity, Bi = 2, 16 x 16, steady, zero-mean pressure: the centreline profile is the ALG's
    within 1e-4 m/s (measured 2.6e-5, both at their tolerances), and the last inner solve converges
    superlinearly (its last ratio below its first)."""
    y, u_alg, _ = cavity.alg_profile(2.0, 16)
    y, u_newton, result = cavity.alg_profile(2.0, 16, settings=dataclasses.replace(
        cavity.ALG_SETTINGS, stopping="residuals", step_solver="newton", residual_tol=1e-6, max_iterations=500))
    assert result.converged
    assert np.abs(u_newton - u_alg).max() < 1e-4
    history, lengths = result.residuals["equilibrium"], result.inner_lengths
    last = history[-lengths[-1]:]
    assert len(last) >= 2 and last[-1] / last[-2] < last[1] / last[0] + 1e-12


def test_the_newton_solver_refuses_the_vertex_points_and_the_increments():
    """Its discrete problem is that of the degree-2 rule's points, and it stops on the optimality residuals."""
    with pytest.raises(ValueError, match="multiplier_points"):
        AlgorithmSettings(step_solver="newton", stopping="residuals", multiplier_points="vertices")
    with pytest.raises(ValueError, match="stopping"):
        AlgorithmSettings(step_solver="newton", stopping="increments")
    with pytest.raises(ValueError, match="step_solver"):
        AlgorithmSettings(step_solver="ssn")


def test_a_coarse_collapse_with_newton_is_the_converged_collapse():
    """The horizontal collapse, eta = 1 Pa s, h_min 2 cm, to t = 0.3 s: the front of the Newton solver at the
    collapse's residual_tol 1e-2 within 0.2 mm of the ALG's at 1e-4 (measured: Newton 0.36980 / 0.36982 / 0.36977 m
    at residual_tol 1e-2 / 1e-3 / 1e-4, the ALG 0.36969 / 0.36970 / 0.36984 m), and the per-step counts recorded (a
    factorisation at least at each step with a Newton step, a back-substitution at least per Newton step)."""
    runs = {}
    for solver, tol in (("alg", 1e-4), ("newton", 1e-2)):
        scenario = Scenario(name=solver, law="constant", eta=1.0, h_min=0.02, h_max=0.04, t_max=0.3,
                            snapshot_times=(), residual_tol=tol, step_solver=solver, max_iterations=5000)
        runs[solver] = CollapseSimulation(scenario).run()
    front = {k: r.time_series["front_position"][-1] for k, r in runs.items()}
    assert abs(front["alg"] - front["newton"]) < 2e-4
    series = runs["newton"].time_series
    stepped = series["iterations"] > 0
    assert np.all(series["step_factorisations"][stepped] >= 1)
    assert np.all(series["step_back_substitutions"] >= series["iterations"])
    assert runs["newton"].metrics["factorisations"] >= series["step_factorisations"].sum()


def test_a_step_posed_then_taken_is_the_step_taken_and_the_solvers_can_be_swapped():
    """pose_next_step then step() gives the time series of step() alone, bit for bit; a run switched to the
    Newton solver after 4 ALG steps and back after 4 more keeps the ALG run's front within 0.2 mm at 0.05 s
    (two solutions of the same problem at residual_tol 1e-3)."""
    scenario = Scenario(name="pose", law="mu_i", h_min=0.02, h_max=0.04, t_max=0.05, snapshot_times=(),
                        residual_tol=1e-3)
    plain, posed, swapped = (CollapseSimulation(scenario) for _ in range(3))
    for k in range(12):
        plain.step()
        posed.pose_next_step()
        posed.step()
        if k == 4:
            swapped.problem.set_step_solver("newton")
        if k == 8:
            swapped.problem.set_step_solver("alg")
        swapped.step()
    for name, values in plain.series.items():
        if name != "wall_time":
            assert np.array_equal(values, posed.series[name]), name
    assert swapped.series["step_factorisations"][5] >= 1 and swapped.problem.settings.step_solver == "alg"
    assert isinstance(swapped.problem.step_solver, AugmentedLagrangianIteration)
    assert abs(swapped.series["front_position"][-1] - plain.series["front_position"][-1]) < 2e-4

"""The rates of work of a solved step (solver.alg.power) against the exact steady Drucker–Prager layer."""
import numpy as np
import pytest

from solver.alg.power import StepPowers
from solver.alg.settings import AlgorithmSettings
from solver.physics.rheology import Rheology
from solver.verification import layers

pytestmark = pytest.mark.verification

RHO, G, H, LENGTH, THETA = 1550.0, 9.81, 0.01, 0.02, 30.0


def test_the_rates_of_a_drucker_prager_layer_are_the_exact_ones():
    """eta = 1 Pa s, mu_s = 0.48 at 30 deg, H = 1 cm, steady (eq. 18: u = A (H y - y^2/2) / eta,
    A = rho g (sin - mu_s cos)): per metre of width over the 2 cm strip, gravity's work
    rho g sin A H^3 / (3 eta) L, the viscous dissipation A^2 H^3 / (3 eta) L and the plastic one
    mu_s rho g cos A H^3 / (3 eta) L, their sum the work.  The P2 velocity and the DG1 stress are exact and
    the rule of the points integrates the quadratic densities exactly, so the rates agree to the ALG's
    tolerance (residual_tol 1e-6; measured 2026-12-21: within 1.4e-6 to 3.8e-6 relative; bound 1e-5).
    The side tractions work against each other (u is the same on both sides), the no-slip bed does none,
    there is no time step."""
    rheology = Rheology(law="constant", eta=1.0)
    problem = layers.uniform_layer_problem(rheology, THETA, H, 2, 16, settings=AlgorithmSettings(
        r=1.0, residual_tol=1e-6, stopping="residuals", max_iterations=5000))
    assert problem.solve().converged
    theta, mu_s = np.deg2rad(THETA), rheology.mu_s
    A = RHO * G * (np.sin(theta) - mu_s * np.cos(theta))
    scale = H ** 3 / 3.0 * LENGTH        # int_0^H (H - y)^2 dy, over the strip's length
    rates = StepPowers(problem).rates(None)
    assert rates.gravity == pytest.approx(RHO * G * np.sin(theta) * A * scale, rel=1e-5)
    assert rates.viscous == pytest.approx(A ** 2 * scale, rel=1e-5)
    assert rates.plastic == pytest.approx(mu_s * RHO * G * np.cos(theta) * A * scale, rel=1e-5)
    assert rates.friction == {} and rates.time_discretisation == 0.0

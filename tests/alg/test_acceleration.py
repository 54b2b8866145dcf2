"""Nesterov's restarted extrapolation of the ALG iteration (solver.alg.acceleration)."""
import dataclasses

import numpy as np
import pytest

from solver import AlgorithmSettings, Rheology
from solver.alg.acceleration import NesterovRestart
from solver.collapse.scenario import Scenario
from solver.errors import ParameterError
from solver.verification import cavity, exact
from solver.verification.layers import uniform_layer_problem


@pytest.mark.verification
@pytest.mark.parametrize("r", [1.0, 10.0])
def test_nesterov_reaches_the_exact_drucker_prager_layer_as_the_plain_alg(r):
    """The same fixed point: the exact layer velocity within 1e-5 with either (measured 17 against 15
    iterations at r = 1, 38 against 67 at r = 10: on this layer the extrapolation gains little)."""
    H, theta, rho, g, eta = 0.1, 30.0, 1550.0, 9.81, 1.0
    results = {}
    for accelerator in ("none", "nesterov"):
        p = uniform_layer_problem(Rheology(law="constant", eta=eta, mu_s=0.48), theta, H, 8, 16,
                                  AlgorithmSettings(r=r, increment_tol=1e-6, accelerator=accelerator), length=H / 2,
                                  rho=rho, g=g)
        result = p.solve()
        xy = p.V.tabulate_dof_coordinates()[:, :2]
        u_exact = exact.drucker_prager_layer(xy[:, 1], H, np.deg2rad(theta), rho, g, eta, 0.48)
        error = np.abs(p.u.x.array.reshape(-1, 2)[:, 0] - u_exact).max() / u_exact.max()
        results[accelerator] = (result.iterations, error)
        assert error < 1e-5, (accelerator, error)
    assert results["nesterov"][0] <= 2 * results["none"][0], results


@pytest.mark.verification
@pytest.mark.parametrize("bingham", [2.0, 5.0])
def test_nesterov_reaches_the_plain_alg_cavity_flow_in_fewer_iterations(bingham):
    """The Bingham lid-driven cavity (16 x 16, r = 10 eta, increments of 1e-5): the same centreline profile
    within 5e-5 m/s (5e-5 U; two solves each stopped at increments of 1e-5: measured 5e-6 m/s at Bi = 2 and
    2.0e-5 at Bi = 5, where min u_x differs from Bi = 2's by 0.02 m/s), in at most 60 % of ALG2's
    iterations.  Measured: 61 against 134 (Bi = 2), 238 against 609 (Bi = 5), 1 096 against 2 100 (Bi = 20).  On the Drucker-Prager
    layer it is no faster (17 against 15 iterations at r = 1, 38 against 67 at r = 10): that flow is
    reached in a few iterations either way."""
    profiles = {}
    for accelerator in ("none", "nesterov"):
        settings = dataclasses.replace(cavity.ALG_SETTINGS, accelerator=accelerator)
        _, u, result = cavity.alg_profile(bingham, 16, settings=settings)
        assert result.converged
        profiles[accelerator] = (u, result.iterations)
    assert np.abs(profiles["nesterov"][0] - profiles["none"][0]).max() <= 5e-5
    assert profiles["nesterov"][1] <= 0.6 * profiles["none"][1], profiles


def contraction(eigenvalues, seed=1):
    """A z + b with the given eigenvalues (symmetric A), its fixed point and the plain iteration's steps to 1e-9."""
    rng = np.random.default_rng(seed)
    n = len(eigenvalues)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    A = Q @ np.diag(eigenvalues) @ Q.T
    b = rng.normal(size=n)
    return A, b, np.linalg.solve(np.eye(n) - A, b)


def steps_to(update, A, b, z_star, tol=1e-9, limit=5000):
    z = np.zeros(len(b))
    for n in range(1, limit + 1):
        z = update(z, A @ z + b)
        if np.linalg.norm(z - z_star) < tol * np.linalg.norm(z_star):
            return n
    return limit + 1


@pytest.mark.unit
def test_nesterov_cuts_the_plain_iterations_on_a_slow_contraction():
    """Eigenvalues in [0, 0.999] (a gradient step of condition number 1000): the plain iteration needs about
    ln(1e9)/1e-3 = 20 700 steps to 1e-9; with the momentum and its restarts 4 329 (measured)."""
    A, b, z_star = contraction(np.linspace(0.0, 0.999, 40))
    plain = steps_to(lambda z, g: g, A, b, z_star, limit=30000)
    fast = NesterovRestart()
    accelerated = steps_to(fast.update, A, b, z_star)
    assert plain > 15000 and accelerated < plain / 4, (plain, accelerated)


@pytest.mark.unit
def test_nesterov_restarts_where_momentum_overshoots_and_still_converges():
    """Eigenvalues down to -0.95 (an oscillating map): momentum alone diverges there (a mode of G(z + (z -
    z_prev)) of modulus 2.3); the restarts keep it convergent, at a cost (measured 3 009 steps against 404
    plain, 2 402 restarts).  The ALG's own map is not like this: see the drucker_prager_layer test."""
    A, b, z_star = contraction(np.linspace(-0.95, 0.95, 20))
    plain = steps_to(lambda z, g: g, A, b, z_star)
    fast = NesterovRestart()
    accelerated = steps_to(fast.update, A, b, z_star)
    assert fast.restarts >= 1 and accelerated < 10 * plain, (plain, accelerated, fast.restarts)


@pytest.mark.unit
def test_an_unknown_accelerator_and_a_bad_restart_factor_are_refused():
    with pytest.raises(ParameterError, match="accelerator"):
        Scenario(accelerator="anderson")
    with pytest.raises(ParameterError, match="accelerator"):
        Scenario(accelerator="fista")
    with pytest.raises(ParameterError, match="eta"):
        NesterovRestart(eta=1.0)

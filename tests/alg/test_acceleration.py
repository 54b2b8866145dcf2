"""Anderson mixing of the ALG iteration (solver.alg.acceleration)."""
import numpy as np
import pytest

from solver import AlgorithmSettings, Rheology
from solver.alg.acceleration import AndersonAcceleration
from solver.collapse.scenario import Scenario
from solver.errors import ParameterError
from solver.verification import exact
from solver.verification.layers import uniform_layer_problem


@pytest.mark.verification
@pytest.mark.parametrize("r", [1.0, 10.0])
def test_anderson_reaches_the_exact_drucker_prager_layer_in_fewer_iterations(r):
    """Same fixed point (the exact layer velocity within 1e-5), at most a third of the plain ALG2 iterations."""
    H, theta, rho, g, eta = 0.1, 30.0, 1550.0, 9.81, 1.0
    results = {}
    for accelerator in ("none", "anderson"):
        p = uniform_layer_problem(Rheology(law="constant", eta=eta, mu_s=0.48), theta, H, 8, 16,
                                  AlgorithmSettings(r=r, tol=1e-6, accelerator=accelerator), length=H / 2,
                                  rho=rho, g=g)
        result = p.solve()
        xy = p.V.tabulate_dof_coordinates()[:, :2]
        u_exact = exact.drucker_prager_layer(xy[:, 1], H, np.deg2rad(theta), rho, g, eta, 0.48)
        error = np.abs(p.u.x.array.reshape(-1, 2)[:, 0] - u_exact).max() / u_exact.max()
        results[accelerator] = (result.iterations, error)
        assert error < 1e-5, (accelerator, error)
    assert results["anderson"][0] <= results["none"][0] / 3, results


@pytest.mark.unit
def test_anderson_solves_a_slow_linear_contraction_like_gmres():
    """On z = A z + b with spectral radius 0.99 (plain iteration: ~2000 steps to 1e-9), depth >= dim converges at once."""
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    A = Q @ np.diag([0.99, 0.9, 0.5, -0.3, 0.1, 0.0]) @ Q.T
    b = rng.normal(size=6)
    z_star = np.linalg.solve(np.eye(6) - A, b)
    mixing, z = AndersonAcceleration(depth=6), np.zeros(6)
    for n in range(1, 30):
        z = mixing.update(z, A @ z + b)
        if np.linalg.norm(z - z_star) < 1e-9 * np.linalg.norm(z_star):
            break
    assert n <= 9, n


@pytest.mark.unit
def test_anderson_rejects_a_bad_depth():
    with pytest.raises(ParameterError, match="anderson_depth"):
        AndersonAcceleration(depth=0)
    with pytest.raises(ParameterError, match="accelerator"):
        Scenario(accelerator="fista")

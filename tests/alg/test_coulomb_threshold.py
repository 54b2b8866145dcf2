"""The fixed point of the Coulomb threshold ``sigma_n = R_n(sigma_n)`` (solver.alg.coulomb.threshold_normal_stress).

The model map is the one measured at the front node of the coarse mu_b = 4.8 collapse at 0.107 s:
``R_n = -6.1 Pa + 0.512 sigma_T`` with ``sigma_T = mu_b [-sigma_n]_+`` (the friction force lifts the
node), whose slope -2.46 makes the plain iteration ``sigma_n <- R_n`` cycle between -6.1 and 0 Pa.
"""
from __future__ import annotations

import numpy as np
import pytest

from solver.alg.coulomb import threshold_normal_stress

MU_B, R0, LIFT = 4.8, -6.1, 0.512


def reaction(sigma_n, slope=-MU_B * LIFT, r0=R0):
    """R_n of a front node: ``r0 + (-slope) [-sigma_n]_+`` (Pa)."""
    return r0 - slope * np.maximum(-sigma_n, 0.0)


def iterate(sigma_n, reaction_of, n, secant=True):
    last = None
    for _ in range(n):
        new, memory = threshold_normal_stress(sigma_n, reaction_of(sigma_n), last)
        last = memory if secant else None
        sigma_n = new
    return sigma_n


@pytest.mark.unit
def test_the_plain_iteration_of_the_measured_front_node_cycles_and_the_bracketed_secant_converges():
    """Fixed point sigma_n* = -6.1 / (1 + 2.4576) = -1.7642 Pa: the plain iteration is still 1.7 Pa away
    after 1 000 iterations, flipping by 6.1 Pa; the secant is within 1e-10 Pa after 5 (the map is linear
    on the bracket, so its second step is exact)."""
    exact = R0 / (1.0 + MU_B * LIFT)
    start = np.array([0.0])
    plain = [iterate(start, reaction, n, secant=False)[0] for n in (1000, 1001)]
    assert min(abs(v - exact) for v in plain) > 1.7 and abs(plain[0] - plain[1]) > 6.0
    assert iterate(start, reaction, 5)[0] == pytest.approx(exact, abs=1e-10)


@pytest.mark.unit
@pytest.mark.parametrize("curvature", [0.2, 1.0, 3.0])
def test_the_secant_converges_on_a_curved_reaction_whose_plain_iteration_cycles(curvature):
    """R_n = -6.1 + 5 [-sigma_n]_+ + c sigma_n^2 (Pa; c = 0.2, 1, 3 1/Pa): the plain iteration does not converge
    (the slope at the fixed point is below -5); the secant is within 1e-10 Pa of the root in 30 iterations
    (8, 11, 14 measured)."""
    def curved(s):
        return reaction(s, -5.0) + curvature * s ** 2
    exact = (6.0 - np.sqrt(36.0 + 4.0 * curvature * 6.1)) / (2.0 * curvature)
    assert curved(np.array([exact]))[0] == pytest.approx(exact, abs=1e-12)
    with np.errstate(over="ignore", invalid="ignore"):
        plain = iterate(np.array([0.0]), curved, 300, secant=False)[0]
    assert not np.isclose(plain, exact, rtol=0, atol=1e-3)     # cycles or runs away (nan)
    assert iterate(np.array([0.0]), curved, 30)[0] == pytest.approx(exact, abs=1e-10)


@pytest.mark.unit
def test_nodes_whose_residual_keeps_its_sign_take_the_plain_step_bit_for_bit():
    """Next to a cycling node, a node with a contracting reaction (R_n = 0.5 sigma_n - 100 Pa) gets exactly
    the plain iterate at every iteration (its residual never changes sign)."""
    def both(sigma_n):
        return np.array([reaction(sigma_n[:1])[0], 0.5 * sigma_n[1] - 100.0])
    sigma, plain, last = np.zeros(2), 0.0, None
    for _ in range(40):
        sigma, last = threshold_normal_stress(sigma, both(sigma), last)
        plain = 0.5 * plain - 100.0
        assert sigma[1] == plain
    assert sigma[0] == pytest.approx(R0 / (1.0 + MU_B * LIFT), abs=1e-10) and sigma[1] == pytest.approx(-200.0, abs=1e-9)


@pytest.mark.unit
def test_a_relaxed_retry_takes_omega_times_the_residual_where_nothing_is_bracketed():
    """omega = 0.5 from sigma_n = 0 with R_n = -10 Pa: -5 Pa."""
    new, _ = threshold_normal_stress(np.zeros(1), np.array([-10.0]), None, 0.5)
    assert new[0] == -5.0

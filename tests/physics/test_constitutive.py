"""Unit tests of the pointwise constitutive laws (fast, no mesh)."""
import numpy as np
import pytest

from solver import Rheology, ParameterError, gravity_vector
from solver.physics import constitutive as law

pytestmark = pytest.mark.unit


def test_tensor_norm_of_simple_shear_is_the_shear_component():
    # D = [[0, a], [a, 0]]: A:A = 2 a^2, ||D|| = |a|
    assert law.tensor_norm(np.array([0.0, 0.0, -3.0])) == pytest.approx(3.0, rel=1e-15)
    # pure extension [[a,0],[0,-a]]: ||D|| = |a|
    assert law.tensor_norm(np.array([2.0, -2.0, 0.0])) == pytest.approx(2.0, rel=1e-15)


def test_yield_limit_eq9_has_no_strength_in_tension():
    p = np.array([-100.0, 0.0, 1000.0])
    np.testing.assert_allclose(law.yield_limit(p, 5.0, 0.48), [5.0, 5.0, 485.0], rtol=1e-15)


def test_mu_i_viscosity_eq14_matches_mu_i_friction_eq11():
    """(14) is built so that 2 eta ||D|| = (mu(I) - mu_s) p with I from (10)."""
    r = Rheology(law="mu_i", eta_min=1e-12)
    D = np.array([0.5, 17.0, 70.0])
    p = np.array([50.0, 1716.0, 200.0])
    eta = r.viscosity(D, p)
    mu = law.friction_coefficient_mu_i(law.inertial_number(D, p, r.k), r.mu_s, r.mu_2, r.I0)
    np.testing.assert_allclose(2 * eta * D, (mu - r.mu_s) * p, rtol=1e-12)


def test_mu_i_viscosity_order_of_magnitude_of_section_3_1():
    """Section 3.1: p = 1716 Pa, ||D|| = 17 1/s give eta about 1.2 Pa s."""
    eta = Rheology(law="mu_i").viscosity(np.array([17.0]), np.array([1716.0]))[0]
    assert eta == pytest.approx(1.2, abs=0.1)


def test_mu_i_viscosity_at_zero_pressure_is_the_floor_and_finite():
    eta = Rheology(law="mu_i", eta_min=0.1).viscosity(np.array([0.0, 50.0, 0.0]), np.array([0.0, 0.0, -5.0]))
    np.testing.assert_array_equal(eta, [0.1, 0.1, 0.1])


def test_inertial_number_and_mu_limits_without_nan():
    I = law.inertial_number(np.array([0.0, 1.0, 1.0]), np.array([0.0, 0.0, 100.0]), 0.035)
    assert I[0] == 0.0 and np.isinf(I[1]) and I[2] == pytest.approx(2 * 0.035 / 10.0, rel=1e-14)
    mu = law.friction_coefficient_mu_i(I, 0.48, 0.73, 0.279)
    assert mu[0] == 0.48 and mu[1] == 0.73 and np.all(np.isfinite(mu))


def test_stress_deviator_eq7_norm_is_2_eta_D_plus_kappa():
    D = np.array([[0.1, -0.1, 0.3], [0.0, 0.0, 0.0]])
    s = law.stress_deviator(D, np.array([2.0, 2.0]), np.array([10.0, 10.0]))
    assert law.tensor_norm(s[0]) == pytest.approx(2 * 2.0 * law.tensor_norm(D[0]) + 10.0, rel=1e-14)
    assert np.all(s[1] == 0.0)


def test_strain_rate_multiplier_eq33_is_consistent_with_eq8():
    """At a fixed point gamma = D, sigma' = T - r D must satisfy the flow rule (8)."""
    rng = np.random.default_rng(1)
    D = rng.normal(size=(50, 3))
    D[:, 1] = -D[:, 0]
    eta, kappa, r = rng.uniform(0.1, 2, 50), rng.uniform(0, 5, 50), 3.0
    sigma = law.stress_deviator(D, eta, kappa)
    gamma = law.strain_rate_multiplier(sigma + r * D, eta, kappa, r)
    np.testing.assert_allclose(gamma, D, rtol=1e-12, atol=1e-14)


def test_strain_rate_multiplier_vanishes_below_yield():
    T = np.array([[3.0, -3.0, 0.0]])
    assert np.all(law.strain_rate_multiplier(T, np.array([1.0]), np.array([3.0]), 1.0) == 0.0)


def test_slip_multiplier_eq34_stick_and_slip():
    sigma_n = np.array([-100.0, -100.0, 50.0])
    S = np.array([40.0, 60.0, 5.0])
    delta = law.slip_multiplier(S, sigma_n, 0.5, 0.1, 10.0)
    assert delta[0] == 0.0                                   # |S| < mu |sigma_n|: stick
    assert delta[1] == pytest.approx(-(60.0 - 50.0) / 10.1, rel=1e-14)
    assert delta[2] == pytest.approx(-5.0 / 10.1, rel=1e-14)  # tension: no friction


@pytest.mark.parametrize("kwargs, key", [
    (dict(law="herschel_bulkley"), "law"),
    (dict(law="bingham", mu_s=0.3), "mu_s"),
    (dict(law="bingham", eta=0.0), "eta"),
    (dict(law="bingham", kappa0=-1.0), "kappa0"),
    (dict(law="constant", mu_2=float("nan")), "mu_2"),
    (dict(law="bingham", eta=float("inf")), "eta"),
    (dict(law="constant", eta=0.0), "eta"),
    (dict(law="mu_i", mu_2=0.3), "mu_2"),
    (dict(law="mu_i", eta_min=-1.0), "eta_min"),
    (dict(mu_s=-0.1), "mu_s"),
    (dict(law="mu_i", k=float("nan")), "k"),
])
def test_bad_rheology_names_the_key(kwargs, key):
    with pytest.raises(ParameterError) as err:
        Rheology(**kwargs)
    assert err.value.key == key and key in str(err.value)


@pytest.mark.parametrize("kwargs", [dict(eta=1.0, kappa0=2.0), dict(eta=0.5, kappa0=0.0, mu_s=0.0),
                                    dict(eta=3.0, kappa0=10.0, mu_s=0.48)])
def test_a_bingham_fluid_has_a_pressure_independent_yield_limit(kwargs):
    r = Rheology(law="bingham", **kwargs)
    p = np.array([-100.0, 0.0, 1000.0, 1e6])
    assert r.mu_s == 0.0
    np.testing.assert_array_equal(r.yield_limit(p), kwargs["kappa0"])
    np.testing.assert_array_equal(r.viscosity(np.array([0.0, 1.0, 5.0, 1e3]), p), kwargs["eta"])
    assert r.reference_viscosity == kwargs["eta"]
    assert Rheology(law="constant", **kwargs).yield_limit(p)[2] == kwargs["kappa0"] + 1000.0 * kwargs.get("mu_s", 0.48)


def test_the_default_rheology_is_the_papers_mu_i():
    r = Rheology()
    assert (r.law, r.mu_s, r.mu_2, r.I0, r.k, r.eta_min, r.kappa0) == ("mu_i", 0.48, 0.73, 0.279, 0.035, 0.1, 0.0)


def test_gravity_in_slope_aligned_coordinates():
    np.testing.assert_allclose(gravity_vector(16.0, 9.81),
                               [9.81 * np.sin(np.deg2rad(16)), -9.81 * np.cos(np.deg2rad(16))], rtol=1e-15)
    with pytest.raises(ParameterError, match="theta"):
        gravity_vector(90.0)


@pytest.mark.unit
@pytest.mark.parametrize("p, D", [(0.0, 0.0), (0.0, 5.0), (-3.0, 0.0), (-3.0, 2.0), (1e-300, 0.0), (1e-300, 1e300)])
def test_the_mu_i_law_at_zero_pressure_and_rest_is_finite(p, D):
    from solver.physics import constitutive as law
    from solver.physics.rheology import Rheology

    rheology = Rheology(law="mu_i")
    eta = rheology.viscosity(np.array([D]), np.array([p]))
    assert np.isfinite(eta).all() and eta[0] >= rheology.eta_min
    kappa = rheology.yield_limit(np.array([p]))
    assert np.isfinite(kappa).all() and kappa[0] >= 0
    I = law.inertial_number(np.array([D]), np.array([p]), rheology.k)
    assert not np.isnan(I).any()
    mu = law.friction_coefficient_mu_i(I, rheology.mu_s, rheology.mu_2, rheology.I0)
    assert rheology.mu_s <= mu[0] <= rheology.mu_2


def test_the_total_viscosity_floor_gives_the_stress_norm_max_of_mu_i_p_and_twice_eta_min_times_the_strain_rate():
    """viscosity_floor "total" (Lagree et al. 2011): ||sigma'|| = max(mu(I) p, 2 eta_min ||D||) at every point,
    against the paper's floor kappa + 2 max(eta, eta_min) ||D||; to round-off (1e-12 relative)."""
    rng = np.random.default_rng(3)
    D = 10.0 ** rng.uniform(-4, 3, 2000)
    p = np.where(rng.random(2000) < 0.1, 0.0, 10.0 ** rng.uniform(-3, 4, 2000))
    total = Rheology(law="mu_i", eta_min=1.71, viscosity_floor="total", mu_s=0.32, mu_2=0.6, I0=0.4, k=0.196)
    eta, kappa = total.local_law(D, p)
    I = law.inertial_number(D, p, total.k)
    expected = np.maximum(law.friction_coefficient_mu_i(I, 0.32, 0.6, 0.4) * p, 2 * 1.71 * D)
    assert np.allclose(kappa + 2 * eta * D, expected, rtol=1e-12, atol=0)
    newtonian = 2 * 1.71 * D > expected * (1 - 1e-12)
    assert 0.2 < newtonian.mean() < 0.9            # both branches are tested
    # the paper's floor is larger wherever the two differ: the stress adds the yield limit to the floor
    paper = Rheology(law="mu_i", eta_min=1.71, mu_s=0.32, mu_2=0.6, I0=0.4, k=0.196)
    eta_p, kappa_p = paper.local_law(D, p)
    assert np.all(kappa_p + 2 * eta_p * D >= expected * (1 - 1e-12))


def test_a_total_viscosity_floor_is_refused_for_a_law_without_a_floor():
    with pytest.raises(ParameterError, match="viscosity_floor"):
        Rheology(law="constant", viscosity_floor="total")
    with pytest.raises(ParameterError, match="viscosity_floor"):
        Rheology(law="mu_i", viscosity_floor="plastic")

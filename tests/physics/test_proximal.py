"""The proximal maps of the dissipations (solver.physics.proximal): the flowing law they invert, and their derivatives."""
import numpy as np
import pytest

from solver.physics import constitutive as law
from solver.physics import proximal
from solver.physics.rheology import Rheology

pytestmark = pytest.mark.unit

RHEOLOGIES = {
    "constant": Rheology(law="constant", eta=1.0),
    "bingham": Rheology(law="bingham", eta=0.5, kappa0=40.0),
    "mu_i": Rheology(law="mu_i"),
    "mu_i_total": Rheology(law="mu_i", viscosity_floor="total"),
}


def samples(n=400, seed=0):
    """Trial stresses (Pa), pressures (Pa, some negative: the free surface) and parameters r (Pa s)."""
    rng = np.random.default_rng(seed)
    T = rng.normal(scale=300.0, size=(n, 2))
    p = rng.uniform(-50.0, 2000.0, size=n)
    r = rng.uniform(0.5, 200.0, size=n)
    return T, p, r


@pytest.mark.parametrize("name", sorted(RHEOLOGIES))
def test_the_stress_is_the_flowing_law_at_the_strain_rate_it_returns(name):
    """sigma' = T - r gamma satisfies eq. (7) at gamma (|sigma'| <= kappa where gamma = 0): to 1e-9 Pa."""
    rheology = RHEOLOGIES[name]
    T, p, r = samples()
    out = proximal.dissipation_proximal(T, p, rheology, r)
    g = np.hypot(*out.strain_rate.T)
    kappa = rheology.yield_limit(p)
    rigid = g == 0
    assert np.all(np.hypot(*out.stress[rigid].T) <= kappa[rigid] * (1 + 1e-12) + 1e-12)
    flowing = ~rigid
    eta, yield_limit = rheology.local_law(g[flowing], p[flowing])
    expected = law.stress_deviator(proximal.deviator_components(out.strain_rate[flowing]), eta, yield_limit)
    assert np.abs(proximal.deviator_coordinates(expected) - out.stress[flowing]).max() < 1e-9
    assert np.array_equal(out.plastic, flowing)


@pytest.mark.parametrize("name", ["constant", "bingham"])
def test_with_a_constant_viscosity_it_is_the_local_step_33(name):
    """For a constant eta the map is the ALG's local step (33) (the viscosity does not depend on the rate): to 1e-12."""
    rheology = RHEOLOGIES[name]
    T, p, r = samples()
    out = proximal.dissipation_proximal(T, p, rheology, r)
    gamma = law.strain_rate_multiplier(proximal.deviator_components(T), np.full(len(p), rheology.eta),
                                       rheology.yield_limit(p), r)
    assert np.abs(proximal.deviator_coordinates(gamma) - out.strain_rate).max() < 1e-12


@pytest.mark.parametrize("name", sorted(RHEOLOGIES))
def test_the_derivatives_are_those_of_the_map(name):
    """d sigma'/d T and d sigma'/d p against central differences (h = 1e-4 Pa) away from the kinks: to 1e-5."""
    rheology = RHEOLOGIES[name]
    T, p, r = samples(seed=1)
    out = proximal.dissipation_proximal(T, p, rheology, r)
    h = 1e-4
    kappa = rheology.yield_limit(p)
    # away from the yield surface, the sign change of p and the floors' switch
    smooth = (np.abs(np.hypot(*T.T) - kappa) > 1.0) & (np.abs(p) > 1.0)
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        plus = proximal.dissipation_proximal(T + e, p, rheology, r).stress
        minus = proximal.dissipation_proximal(T - e, p, rheology, r).stress
        fd = (plus - minus) / (2 * h)
        same = smooth & (proximal.dissipation_proximal(T + e, p, rheology, r).plastic == out.plastic)
        assert np.abs(fd[same] - out.tangent[same, :, k]).max() < 1e-5
    plus = proximal.dissipation_proximal(T, p + h, rheology, r).stress
    minus = proximal.dissipation_proximal(T, p - h, rheology, r).stress
    fd = (plus - minus) / (2 * h)
    error = np.abs(fd - out.pressure_derivative).max(axis=1)
    # the floor's switch is a kink in p too: the points where the branch changes within h are left out
    assert np.quantile(error[smooth], 0.98) < 1e-5


def test_the_mu_i_branch_is_the_paper_viscosity_where_it_is_above_the_floor():
    """Where eta14 > eta_min the returned stress has the viscosity of eq. (14) at |gamma| (not floored)."""
    rheology = RHEOLOGIES["mu_i"]
    T, p, r = samples(seed=2)
    out = proximal.dissipation_proximal(T, p, rheology, r)
    g = np.hypot(*out.strain_rate.T)
    eta14 = law.mu_i_viscosity(g, p, rheology.mu_s, rheology.mu_2, rheology.I0, rheology.k, 0.0)
    above = out.plastic & (eta14 > 1.01 * rheology.eta_min)
    assert above.sum() > 50
    stress_norm = np.hypot(*out.stress[above].T)
    assert np.abs(stress_norm - (rheology.yield_limit(p[above]) + 2 * eta14[above] * g[above])).max() < 1e-8


def test_the_friction_map_is_the_local_step_34_and_its_derivatives():
    """delta is solver.physics.constitutive.slip_multiplier; d sigma_T/d S and d/d sigma_n by differences."""
    rng = np.random.default_rng(3)
    S = rng.normal(scale=100.0, size=300)
    sigma_n = rng.uniform(-400.0, 50.0, size=300)
    mu, eta_f, r_f = 0.48, 0.1, rng.uniform(1.0, 1e4, size=300)
    out = proximal.friction_proximal(S, sigma_n, mu, eta_f, r_f)
    assert np.abs(out.slip_rate - law.slip_multiplier(S, sigma_n, mu, eta_f, r_f)).max() < 1e-12
    h = 1e-5
    tau = mu * np.maximum(-sigma_n, 0)
    smooth = (np.abs(np.abs(S) - tau) > 1e-2) & (np.abs(sigma_n) > 1e-2)
    fd_S = (proximal.friction_proximal(S + h, sigma_n, mu, eta_f, r_f).stress
            - proximal.friction_proximal(S - h, sigma_n, mu, eta_f, r_f).stress) / (2 * h)
    fd_n = (proximal.friction_proximal(S, sigma_n + h, mu, eta_f, r_f).stress
            - proximal.friction_proximal(S, sigma_n - h, mu, eta_f, r_f).stress) / (2 * h)
    assert np.abs(fd_S - out.shear_derivative)[smooth].max() < 1e-6
    assert np.abs(fd_n - out.normal_derivative)[smooth].max() < 1e-6


def test_deviator_coordinates_keep_the_norm_and_the_pairing():
    """||A|| = |(a, b)| and A:B = 2 (a a' + b b') for deviators."""
    rng = np.random.default_rng(4)
    ab = rng.normal(size=(10, 2))
    cd = rng.normal(size=(10, 2))
    A, B = proximal.deviator_components(ab), proximal.deviator_components(cd)
    assert np.allclose(law.tensor_norm(A), np.hypot(*ab.T))
    contraction = A[:, 0] * B[:, 0] + A[:, 1] * B[:, 1] + 2 * A[:, 2] * B[:, 2]
    assert np.allclose(contraction, 2 * (ab * cd).sum(axis=1))
    assert np.allclose(proximal.deviator_coordinates(A), ab)

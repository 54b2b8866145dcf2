"""The Hadamard well-posedness of the rheologies and the growth rates of their Kelvin modes (study.well_posedness)."""
import numpy as np
import pytest

from solver.physics import constitutive
from solver.physics.rheology import Rheology, RheologyParameters
from study import well_posedness as wp

pytestmark = pytest.mark.unit

#: Jop, Forterre & Pouliquen (Nature 441, 2006), glass beads: mu_s = tan 20.9 deg, mu_2 = tan 32.76 deg, I0 = 0.279.
JOP = wp.Law("mu_i", mu_s=np.tan(np.radians(20.9)), mu_2=np.tan(np.radians(32.76)), I0=0.279, eta_min=1e-12)
PAPER = wp.Law("mu_i", eta_min=1e-12)      # Table 1's mu(I) without its floor


def barker_c(I, law):
    """Barker et al. (2015) / Barker & Gray (2017, eq. 3.9), written out: well-posed iff C < 0."""
    mu = law.mu_s + (law.mu_2 - law.mu_s) / (1.0 + law.I0 / I)
    nu = I * (law.mu_2 - law.mu_s) * law.I0 / (I + law.I0) ** 2 / mu
    return 4.0 * nu ** 2 - 4.0 * nu + mu ** 2 * (1.0 - nu / 2.0) ** 2, mu, nu


def state_at(I, p, law):
    """The shear rate of inertial number I at pressure p: gamma_dot = I sqrt(p) / k."""
    return I * np.sqrt(p) / law.k


@pytest.mark.parametrize("law", [JOP, PAPER], ids=["jop2006", "table1"])
def test_the_general_condition_is_barkers_for_mu_of_I_times_p(law):
    I = np.array([1e-5, 1e-3, 0.01, 0.02, 0.05, 0.1, 0.3, 0.5, 1.0, 3.0, 100.0])
    p = np.array([5.0, 50.0, 500.0, 2000.0])[:, None]
    s = wp.sensitivities(law, state_at(I, p, law), p)
    c, mu, nu = barker_c(I, law)
    assert not s["floored"].any()
    np.testing.assert_allclose(s["mu"], np.broadcast_to(mu, s["mu"].shape), rtol=1e-12)
    np.testing.assert_allclose(s["alpha"], np.broadcast_to(nu, s["alpha"].shape), rtol=1e-9)
    np.testing.assert_allclose(s["beta"], np.broadcast_to(mu * (1 - nu / 2), s["beta"].shape), rtol=1e-12)
    np.testing.assert_allclose(wp.hadamard_discriminant(s["mu"], s["alpha"], s["pi"]),
                               np.broadcast_to(c, s["mu"].shape), rtol=1e-9, atol=1e-12)
    assert (wp.well_posed(s["alpha"], s["beta"]) == (c < 0)).all()
    assert (nu < 0.5).all()       # where the general condition and Barker's coincide


def test_barkers_discriminant_decides_alone_below_half_rate_sensitivity():
    rng = np.random.default_rng(1)
    alpha, beta = rng.uniform(-0.3, 0.5, 20000), rng.uniform(-0.99, 0.99, 20000)
    assert (wp.well_posed(alpha, beta) == (wp.hadamard_discriminant(1.0, alpha, beta) < 0)).all()
    # above 1/2 H may be >= 0 while well-posed: the Newtonian fluid (H = 0) and a shear-thickening one
    assert wp.well_posed(1.0, 0.0) and wp.hadamard_discriminant(1.0, 1.0, 0.0) == 0.0
    assert wp.well_posed(1.5, 0.3) and wp.hadamard_discriminant(1.0, 1.5, 0.3) > 0.0
    assert not wp.well_posed(0.9, 1.0)         # |beta| >= 1: the pressure equation degenerates


def test_the_coulomb_law_is_ill_posed_at_every_state():
    law = wp.Law("coulomb")
    g, p = np.geomspace(1e-3, 1e3, 7), np.geomspace(1.0, 1e4, 5)[:, None]
    s = wp.sensitivities(law, g, p)
    assert (s["alpha"] == 0).all() and not wp.well_posed(s["alpha"], s["beta"]).any()
    np.testing.assert_allclose(wp.hadamard_discriminant(s["mu"], s["alpha"], s["pi"]), 0.48 ** 2, rtol=1e-12)
    root = np.sqrt(1 - 0.48 ** 2)      # min Q = -mu_s p/gamma_dot (1 - s)/(1 + s): 0.065378 mu_s p / gamma_dot
    np.testing.assert_allclose(wp.min_principal_coefficient(s["alpha"], s["beta"], s["eta_s"]),
                               -0.48 * p / g * (1 - root) / (1 + root), rtol=1e-12)
    assert (1 - root) / (1 + root) == pytest.approx(0.065378, abs=1e-6)


def test_the_well_posed_range_of_jops_mu_of_I():
    assert wp.jop_bounds(JOP) == pytest.approx([0.019350, 0.85227], rel=1e-4)
    assert wp.jop_bounds(PAPER) == pytest.approx([0.058702, 0.38115], rel=1e-4)
    I = np.array([0.005, 0.019, 0.0197, 0.5, 0.85, 0.86, 5.0])
    s = wp.sensitivities(JOP, state_at(I, 1000.0, JOP), 1000.0)
    assert wp.well_posed(s["alpha"], s["beta"]).tolist() == [False, False, True, True, True, False, False]


def test_the_constant_viscosity_law_is_ill_posed_below_a_strain_rate_proportional_to_p_over_eta():
    c = 0.48 * (1 - np.sqrt(1 - 0.48 ** 2)) / (2 * (1 + np.sqrt(1 - 0.48 ** 2)))
    assert c == pytest.approx(0.015691, abs=1e-6)
    for eta in (10.0, 1.0, 0.1):
        law = wp.Law("constant", eta=eta)
        p = np.array([10.0, 200.0, 2000.0])
        for factor, expected in ((0.99, False), (1.01, True)):
            s = wp.sensitivities(law, wp.gamma_dot_of(factor * c * p / eta), p)
            assert (wp.well_posed(s["alpha"], s["beta"]) == expected).all()


def test_the_closed_form_minimum_over_directions_matches_a_scan():
    rng = np.random.default_rng(2)
    alpha, beta, eta = rng.uniform(-0.2, 1.5, 300), rng.uniform(-0.99, 0.99, 300), rng.uniform(0.1, 10.0, 300)
    b = np.linspace(-1.0, 1.0, 200001)
    scan = np.array([wp.principal_coefficient(b, *v).min() for v in zip(alpha, beta, eta)])
    np.testing.assert_allclose(wp.min_principal_coefficient(alpha, beta, eta), scan, atol=1e-9 * eta.max())
    assert ((scan > 0) == wp.well_posed(alpha, beta)).all()


@pytest.mark.parametrize("rheology, law", [
    (Rheology(law="constant", eta=1.0), wp.Law("constant", eta=1.0)),
    (Rheology(law="constant", eta=0.1), wp.Law("constant", eta=0.1)),
    (Rheology(law="mu_i"), wp.Law("mu_i")),
    (Rheology(law="mu_i", viscosity_floor="total"), wp.Law("mu_i", viscosity_floor="total")),
], ids=["eta1", "eta0.1", "mu_i", "mu_i_total"])
def test_stress_and_growth_rate_follow_a_direct_linearisation_of_the_codes_law(rheology, law):
    """tau is the code's ||sigma'|| = kappa + 2 eta ||D||; the Kelvin-mode rate equals the one solved from the
    linearised momentum and continuity equations with the code's sigma'(D, p) differentiated numerically."""
    states = [(20.0, 1000.0), (2.0, 200.0), (200.0, 20.0), (600.0, 5.0)]      # (gamma_dot, p); the last two floored
    for g, p in states:
        eta, kappa = rheology.local_law(np.array([g / 2]), np.array([p]))
        assert wp.sensitivities(law, g, p)["tau"] == pytest.approx(float(kappa[0] + eta[0] * g), rel=1e-12)
        for k in (3.0, 300.0):
            for theta in (0.3, 1.1, 2.0, 2.9):
                direct = direct_rate(rheology, k, theta, g, p, law.rho)
                assert wp.instantaneous_growth_rate(k, theta, g, p, law) == pytest.approx(direct, rel=1e-5, abs=1e-6)


def direct_rate(rheology, k, theta, g, p, rho, eps=1e-6):
    """d ln A/dt of u' = A t exp(i k(t).x) in u = (g y, 0): rho du/dt = -i k p' + i k.sigma'' - rho (u'.grad) u,
    k(t).du/dt = -dk/dt.u', dk/dt = -(grad u)^T k; sigma'' by central differences of the code's sigma'."""
    def stress(D, pressure):
        eta, kappa = rheology.local_law(constitutive.tensor_norm(D[None]), np.array([pressure]))
        return constitutive.stress_deviator(D[None], eta, kappa)[0]

    D0 = np.array([0.0, 0.0, g / 2])
    e, t = np.array([np.cos(theta), np.sin(theta)]), np.array([-np.sin(theta), np.cos(theta)])
    kv = k * e
    G = 0.5j * (np.outer(kv, t) + np.outer(t, kv))
    dD = np.array([G[0, 0], G[1, 1], G[0, 1]])
    along = lambda v: (stress(D0 + eps * g * v, p) - stress(D0 - eps * g * v, p)) / (2 * eps * g)
    d_sigma = along(dD.real) + 1j * along(dD.imag)
    d_sigma_dp = (stress(D0, p * (1 + eps)) - stress(D0, p * (1 - eps))) / (2 * eps * p)
    div = lambda s: 1j * np.array([kv[0] * s[0] + kv[1] * s[2], kv[0] * s[2] + kv[1] * s[1]])
    grad_u = np.array([[0.0, g], [0.0, 0.0]])
    A, r = np.zeros((3, 3), complex), np.zeros(3, complex)
    A[:2, :2], A[:2, 2], r[:2] = rho * np.eye(2), 1j * kv - div(d_sigma_dp), div(d_sigma) - rho * grad_u @ t
    A[2, :2], r[2] = kv, (grad_u.T @ kv) @ t
    x = np.linalg.solve(A, r)
    assert abs((t @ x[:2]).imag) < 1e-9 * (1 + abs(t @ x[:2]))
    return float((t @ x[:2]).real)


def test_an_ill_posed_state_grows_like_k_squared_without_bound():
    law, g, p = wp.Law("constant", eta=1.0), 10.0, 1000.0      # ||D|| = 5/s at 1 kPa: eta 1 is below 0.0157 p/||D||
    s = wp.sensitivities(law, g, p)
    q = wp.min_principal_coefficient(s["alpha"], s["beta"], s["eta_s"])
    assert q == pytest.approx(1.0 - 0.48 * 1000 / 10 * 0.0653777, rel=1e-5)       # -2.1381 Pa s
    rates = wp.growth_rate(np.array([1e3, 1e4, 2e4, 1e5]), g, p, law)
    assert rates[1] == pytest.approx(1e8 * -q / law.rho, rel=1e-3)                # 1.379e5 1/s at 1e4 1/m
    assert rates[2] / rates[1] == pytest.approx(4.0, rel=1e-3)
    assert rates[3] == pytest.approx(1e10 * -q / law.rho, rel=1e-3)
    assert wp.grid_growth_rate(0.0033, g, p, law) == pytest.approx((np.pi / 0.0033) ** 2 * -q / law.rho)
    assert np.isinf(wp.damped_wavenumber(g, p, law)) and wp.damped_wavelength(g, p, law) == 0.0
    # the exact Kelvin-mode evolution over 50 ms: the best log amplification grows like k0^2 (unbounded)
    angles = np.linspace(0, np.pi, 90, endpoint=False)
    best = [max(wp.kelvin_log_amplification(k0, th, 0.05, g, p, law) for th in angles) for k0 in (400.0, 800.0)]
    assert best[0] == pytest.approx(10.13, rel=1e-2) and best[1] / best[0] == pytest.approx(4.0, rel=2e-2)


def test_a_well_posed_state_grows_boundedly_and_is_damped_below_its_cutoff_wavelength():
    law, g, p = wp.Law("constant", eta=1.0), 20.0, 200.0      # ||D|| = 10/s at 200 Pa
    s = wp.sensitivities(law, g, p)
    assert wp.min_principal_coefficient(s["alpha"], s["beta"], s["eta_s"]) == pytest.approx(0.68619, rel=1e-4)
    kc = wp.damped_wavenumber(g, p, law)
    assert kc == pytest.approx(97.87, rel=1e-3)
    assert wp.damped_wavelength(g, p, law) == pytest.approx(0.06420, rel=1e-3)             # 6.4 cm
    assert wp.converging_mesh(g, p, law) == pytest.approx(0.03210, rel=1e-3)
    k = np.linspace(0.0, 2000.0, 2001)
    rates = wp.growth_rate(k, g, p, law)
    assert rates[0] == pytest.approx(13.336, rel=1e-3) and (rates <= rates[0] + 1e-12).all()   # 0.667 gamma_dot
    assert wp.growth_rate(kc, g, p, law) == pytest.approx(0.0, abs=1e-9) and (rates[k > 1.001 * kc] < 0).all()
    assert wp.grid_growth_rate(0.0033, g, p, law) < 0


def test_the_kelvin_mode_of_a_newtonian_fluid_keeps_its_vorticity():
    law = wp.Law("constant", mu_s=0.0, eta=1.0)         # beta = 0: A k exp(int nu k^2 dt) is constant
    k0, theta0, T, g = 200.0, 0.3, 0.5, 10.0
    t = np.linspace(0.0, T, 200001)
    kx, ky = k0 * np.cos(theta0), k0 * np.sin(theta0) - g * k0 * np.cos(theta0) * t
    k2 = kx ** 2 + ky ** 2
    exact = np.log(k0 / np.sqrt(k2[-1])) - np.sum(0.5 * (k2[1:] + k2[:-1]) * np.diff(t)) / law.rho
    assert wp.kelvin_log_amplification(k0, theta0, T, g, 100.0, law, steps=20000) == pytest.approx(exact, rel=1e-7)


def test_the_floor_of_mu_of_I_is_the_constant_viscosity_law_with_eta_min():
    g, p = np.array([600.0, 1e4]), np.array([5.0, 100.0])
    floored, dp = wp.sensitivities(wp.Law("mu_i"), g, p), wp.sensitivities(wp.Law("constant", eta=0.1), g, p)
    assert floored["floored"].all()
    for name in ("tau", "alpha", "beta"):
        np.testing.assert_allclose(floored[name], dp[name], rtol=1e-12)
    total = wp.sensitivities(wp.Law("mu_i", viscosity_floor="total"), g, p)
    assert total["floored"].all() and (total["alpha"] == 1).all() and (total["beta"] == 0).all()


def test_the_snapshot_fraction_counts_the_flowing_area_only():
    law = wp.Law("constant", eta=1.0)
    # ||D||, p: rigid, ill-posed (1/s at 1 kPa), well-posed (20/s at 100 Pa), tension (p < 0, well-posed)
    D, p = np.array([0.0, 1.0, 20.0, 5.0]), np.array([500.0, 1000.0, 100.0, -10.0])
    out = wp.snapshot_well_posedness(p, D, law, areas=np.array([5.0, 1.0, 2.0, 1.0]), h=0.0033,
                                     speed=np.array([0.0, 1.0, 1.0, 2.0]))
    assert out["flowing_fraction"] == pytest.approx(4 / 9)
    assert out["ill_posed_fraction"] == pytest.approx(1 / 4) and out["mask"].tolist() == [False, True, False, False]
    assert out["ill_posed_low_p"] == 0.0 and out["floored_fraction"] == 0.0
    assert out["ill_posed_energy"] == pytest.approx(1 / 7)     # area x speed^2: 1 of 1 + 2 + 4
    assert out["grid_growth"] == pytest.approx(float(wp.grid_growth_rate(0.0033, 2.0, 1000.0, law)))
    still = wp.snapshot_well_posedness(p, D, law, flowing=30.0)      # nothing flows: no fraction
    assert still["flowing_fraction"] == 0.0 and np.isnan(still["ill_posed_fraction"])


def test_the_law_of_the_codes_parameters_and_the_cell_helpers():
    bingham = wp.Law.of(RheologyParameters(law="bingham", eta=2.0, kappa0=3.0))
    assert (bingham.law, bingham.mu_s, bingham.eta, bingham.kappa0) == ("constant", 0.0, 2.0, 3.0)
    assert wp.Law.of(RheologyParameters()) == wp.Law()
    tri, x, y = np.array([[0, 1, 2]]), np.array([0.0, 2.0, 0.0]), np.array([0.0, 0.0, 1.0])
    assert wp.cell_areas(x, y, tri).tolist() == [1.0]
    assert wp.cell_means(tri, np.array([1.0, 2.0, 6.0])).tolist() == [3.0]
    with pytest.raises(ValueError):
        wp.Law("bingham")


def test_the_state_table_and_the_cells_of_an_archive_snapshot():
    rows = wp.state_table(wp.Law("constant", eta=1.0), [1000.0, 200.0], [5.0, 10.0], h=0.0033)
    assert [(r["p"], r["D"], r["well_posed"]) for r in rows] == [(1000.0, 5.0, False), (1000.0, 10.0, False),
                                                                (200.0, 5.0, True), (200.0, 10.0, True)]
    assert rows[3]["damped_wavelength"] == pytest.approx(0.06420, rel=1e-3) and rows[0]["grid_growth"] > 0
    assert rows[0]["min_Q"] == pytest.approx(-2.13813, rel=1e-5) and rows[0]["damped_wavelength"] == 0.0

    class Var:
        def __init__(self, values):
            self.values = np.asarray(values)

    ds = {"mesh0_face_nodes": Var([[0, 1, 2]]), "mesh0_pressure": Var([0.0, 300.0, 600.0]),
          "mesh0_strain_rate_norm": Var([2.0]), "mesh0_node_x": Var([0.0, 1.0, 0.0]),
          "mesh0_node_y": Var([0.0, 0.0, 1.0]), "mesh0_speed": Var([0.0, 0.3, 0.6])}
    p, D, areas, speed = wp.snapshot_cells(ds, 0)
    assert (p.tolist(), D.tolist(), areas.tolist()) == ([300.0], [2.0], [0.5]) and speed == pytest.approx([0.3])

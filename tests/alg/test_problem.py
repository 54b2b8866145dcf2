"""Verification of the ALG solver core against exact solutions (issue: solver core, section 3).

The layers are :func:`solver.verification.layers.uniform_layer_problem`: a strip whose
sides carry the exact traction of the uniform layer.
"""
import numpy as np
import pytest
import ufl
from dolfinx import fem

from solver import (AlgorithmSettings, ConvergenceError, CoulombFriction, NoSlip, ParameterError,
                    Rheology, Traction, Velocity, ViscoplasticProblem, gravity_vector)
from solver.verification import exact
from solver.mesh import simple as meshes
from solver.verification.layers import uniform_layer_problem

pytestmark = pytest.mark.verification

RHO, G = 1550.0, 9.81


def layer_problem(rheology, theta_deg, H, nx, ny, settings):
    return uniform_layer_problem(rheology, theta_deg, H, nx, ny, settings, rho=RHO, g=G)


def velocity_at_nodes(problem):
    xy = problem.V.tabulate_dof_coordinates()[:, :2]
    return xy, problem.u.x.array.reshape(-1, 2)


def test_drucker_prager_layer_constant_viscosity():
    """Test 1: theta = 30 deg, mu_s = 0.48, eta = 1 Pa s; u quadratic in y."""
    H, theta, eta = 0.1, 30.0, 1.0
    problem = layer_problem(Rheology(law="constant", eta=eta, mu_s=0.48), theta, H, 4, 16,
                            AlgorithmSettings(r=1.0, increment_tol=1e-8))
    result = problem.solve()
    xy, u = velocity_at_nodes(problem)
    u_exact = exact.drucker_prager_layer(xy[:, 1], H, np.deg2rad(theta), RHO, G, eta, 0.48)
    assert np.abs(u[:, 0] - u_exact).max() / u_exact.max() < 1e-3
    assert np.abs(u[:, 1]).max() / u_exact.max() < 1e-3
    fields = problem.nodal_fields()
    p_exact = exact.layer_pressure(fields["x"][:, 1], H, np.deg2rad(theta), RHO, G)
    assert np.abs(fields["pressure"] - p_exact).max() / p_exact.max() < 1e-3
    assert result.iterations < 200


def test_bagnold_layer_mu_i():
    """Test 2: mu(I) layer at 28 deg, negligible eta_min: the Bagnold profile within 1 %.

    eta_min = 0.01 Pa s binds only where p < 0.2 Pa, the top 15 micrometres
    of the 5 cm layer (eta of eq. 14 is about 0.025 sqrt(p) here).
    """
    H, theta = 0.05, 28.0
    rheology = Rheology(law="mu_i", eta_min=1e-2)
    problem = layer_problem(rheology, theta, H, 2, 16, AlgorithmSettings(r=1.0, increment_tol=1e-6))
    problem.solve()
    xy, u = velocity_at_nodes(problem)
    u_exact = exact.bagnold_layer(xy[:, 1], H, np.deg2rad(theta), RHO, G,
                                  rheology.mu_s, rheology.mu_2, rheology.I0, rheology.k)
    # nodes off the bed (the dof coordinates of bed nodes carry round-off of the BLAS: y ~ 1e-20 m)
    below = (xy[:, 1] < 0.9 * H) & (xy[:, 1] > 1e-9 * H)
    relative = np.abs(u[below, 0] - u_exact[below]) / u_exact[below]
    assert relative.max() < 0.01
    # the whole profile, surface included, within 1 % of the surface speed
    assert np.abs(u[:, 0] - u_exact).max() / u_exact.max() < 0.01


def test_bingham_layer_plug_within_one_cell():
    """Test 3: mu_s = 0, kappa0 = 200 Pa, eta = 10 Pa s: sheared base, rigid plug above y_p."""
    H, theta, eta, kappa0, ny = 0.1, 30.0, 10.0, 200.0, 20
    rheology = Rheology(law="constant", eta=eta, mu_s=0.0, kappa0=kappa0)
    problem = layer_problem(rheology, theta, H, 2, ny, AlgorithmSettings(r=10.0, increment_tol=1e-8))
    problem.solve()
    y_p = exact.bingham_plug_height(H, np.deg2rad(theta), RHO, G, kappa0)
    fields = problem.nodal_fields()
    rigid = np.all(problem.gamma.x.array.reshape(-1, 3) == 0.0, axis=1)
    y_plug = fields["x"][rigid, 1].min()
    assert abs(y_plug - y_p) <= H / ny
    xy, u = velocity_at_nodes(problem)
    u_exact = exact.bingham_layer(xy[:, 1], H, np.deg2rad(theta), RHO, G, eta, kappa0)
    assert np.abs(u[:, 0] - u_exact).max() / u_exact.max() < 0.01


@pytest.mark.parametrize("omega_n", [1.0, 0.3])
@pytest.mark.parametrize("theta_deg", [30.0, 20.0])
def test_rigid_block_slides_or_sticks(theta_deg, omega_n):
    """Test 4: a rigid block (kappa0 = 1e5 Pa) on a Coulomb bed, one backward-Euler step from rest.

    With the normal stress of the threshold relaxed (omega_n = 0.3, the
    retry of a failed collapse step) the iteration has the same fixed point.

    A thin block (H/L = 0.04) keeps the tipping couple of the basal friction
    small: it concentrates normal stress at the block's ends and can put
    the rear end in tension, where [-sigma_n]_+ = 0 (about mu^2 H/(2L) of
    extra friction, 0.5 % here).
    """
    dt, mu_b = 0.01, 0.48
    msh, tags = meshes.rectangle(0.5, 0.02, 25, 2)
    problem = ViscoplasticProblem(
        msh, tags, Rheology(law="constant", eta=1.0, mu_s=0.0, kappa0=1e5),
        {meshes.BOTTOM: CoulombFriction(mu=mu_b)}, density=RHO,
        gravity=gravity_vector(theta_deg, G), dt=dt,
        settings=AlgorithmSettings(r=100.0, increment_tol=1e-8, normal_stress_relaxation=omega_n))
    problem.solve()
    u = problem.u.x.array.reshape(-1, 2)
    theta = np.deg2rad(theta_deg)
    acceleration = G * (np.sin(theta) - mu_b * np.cos(theta))
    if acceleration > 0:
        assert u[:, 0].mean() / dt == pytest.approx(acceleration, rel=0.01)
        assert np.ptp(u[:, 0]) / u[:, 0].mean() < 1e-4      # rigid translation
    else:
        assert np.abs(u).max() < 1e-7                       # m/s, vs 8e-3 when sliding


def test_the_problem_reads_omega_n_from_its_relaxation_object_once_per_solve():
    """A problem given an object with a method omega_n() reads omega_n from it once per solve and solves as
    with the same omega_n in its settings: the same iterates to the last bit; a value out of (0, 1] is refused."""
    dt = 0.01
    msh, tags = meshes.rectangle(0.5, 0.02, 10, 2)

    class Counting:
        calls = 0

        def omega_n(self):
            Counting.calls += 1
            return 0.3

    def solved(**relaxation):
        problem = ViscoplasticProblem(
            msh, tags, Rheology(law="constant", eta=1.0, mu_s=0.0, kappa0=1e5),
            {meshes.BOTTOM: CoulombFriction(mu=0.48)}, density=RHO, gravity=gravity_vector(30.0, G), dt=dt,
            settings=AlgorithmSettings(r=100.0, increment_tol=1e-6,
                                       normal_stress_relaxation=0.3 if not relaxation else 1.0), **relaxation)
        return problem.solve(), problem.u.x.array.copy()

    given, u_given = solved(normal_stress_relaxation=Counting())
    from_settings, u_settings = solved()
    assert Counting.calls == 1 and given.iterations == from_settings.iterations > 1
    assert np.array_equal(u_given, u_settings)

    class OutOfRange:
        def omega_n(self):
            return 1.5
    with pytest.raises(ParameterError, match=r"normal_stress_relaxation.omega_n\(\) = 1.5: must be a number in"):
        solved(normal_stress_relaxation=OutOfRange())


def test_each_iteration_is_decided_by_its_first_residual_above_the_bound_and_the_last_has_them_all():
    """The sliding block of test 4 (30 deg, a Coulomb bed), stopping on the residuals: in every iteration
    the measures of DECISION_ORDER are computed up to the first above its bound (NaN after it), and the
    converged iteration has every measure (the solve's final residuals), all below the bounds."""
    from solver.alg.residuals import DECISION_ORDER, FORCE_RESIDUALS, INCREMENTS, OPTIMALITY_RESIDUALS
    msh, tags = meshes.rectangle(0.5, 0.02, 25, 2)
    problem = ViscoplasticProblem(
        msh, tags, Rheology(law="constant", eta=1.0, mu_s=0.0, kappa0=1e5),
        {meshes.BOTTOM: CoulombFriction(mu=0.48)}, density=RHO, gravity=gravity_vector(30.0, G), dt=0.01,
        settings=AlgorithmSettings(r=100.0, residual_tol=1e-6, stopping="residuals"))
    result = problem.solve()
    history = result.residuals
    bound = {name: problem.acceleration_tolerance if name in FORCE_RESIDUALS else problem.velocity_tolerance
             for name in OPTIMALITY_RESIDUALS}
    assert result.converged and result.iterations >= 5
    for i in range(result.iterations - 1):
        values = [history[name][i] for name in DECISION_ORDER]
        first_above = next(k for k, (name, v) in enumerate(zip(DECISION_ORDER, values)) if v > bound[name])
        assert np.all(np.isfinite(values[:first_above + 1])) and np.all(np.isnan(values[first_above + 1:]))
        assert all(np.isnan(history[name][i]) for name in INCREMENTS)
    final = result.final_residuals
    assert all(np.isfinite(final[name]) for name in OPTIMALITY_RESIDUALS + INCREMENTS)
    assert all(final[name] <= bound[name] for name in OPTIMALITY_RESIDUALS)


def test_resting_column_is_hydrostatic():
    """Test 5: mu(I) column between Coulomb walls on a Coulomb bed stays at rest."""
    H, L = 0.14, 0.2
    msh, tags = meshes.rectangle(L, H, 10, 7)
    problem = ViscoplasticProblem(
        msh, tags, Rheology(law="mu_i"),
        {meshes.LEFT: CoulombFriction(mu=0.18), meshes.RIGHT: CoulombFriction(mu=0.18),
         meshes.BOTTOM: CoulombFriction(mu=0.48)},
        density=RHO, gravity=gravity_vector(0.0, G), dt=1e-3)
    result = problem.solve()
    assert result.iterations <= 3
    assert np.abs(problem.u.x.array).max() < 1e-10
    fields = problem.nodal_fields()
    p_exact = RHO * G * (H - fields["x"][:, 1])
    assert np.abs(fields["pressure"] - p_exact).max() < 1e-8 * RHO * G * H
    bed = problem.coulomb_state()[meshes.BOTTOM]
    np.testing.assert_allclose(bed.sigma_n, -RHO * G * H, rtol=1e-8)
    assert np.abs(bed.sigma_T).max() < 1e-8 * RHO * G * H


def _manufactured_errors(n):
    msh, tags = meshes.rectangle(1.0, 1.0, n, n)
    eta = 1.0
    force, stress = exact.manufactured_stokes_data(msh, eta)
    u_exact = lambda x: np.stack(exact.manufactured_velocity(x[0], x[1]))  # noqa: E731
    problem = ViscoplasticProblem(
        msh, tags, Rheology(law="constant", eta=eta, mu_s=0.0),
        {meshes.LEFT: Velocity(u_exact), meshes.RIGHT: Velocity(u_exact), meshes.BOTTOM: Velocity(u_exact),
         meshes.TOP: Traction(stress * ufl.as_vector([0.0, 1.0]))},
        density=1.0, gravity=(0.0, 0.0), body_force=force,
        settings=AlgorithmSettings(r=50.0, increment_tol=1e-12, velocity_scale=1.0, strain_rate_scale=1.0,
                                   stress_scale=1.0))
    problem.solve()
    X = ufl.SpatialCoordinate(msh)
    e = problem.u - ufl.as_vector(exact.manufactured_velocity(X[0], X[1], exact.UFL))
    l2 = np.sqrt(fem.assemble_scalar(fem.form(ufl.inner(e, e) * ufl.dx)))
    h1 = np.sqrt(fem.assemble_scalar(fem.form(ufl.inner(ufl.grad(e), ufl.grad(e)) * ufl.dx)))
    return l2, h1


def test_newtonian_manufactured_solution_convergence_orders():
    """Test 6: kappa = 0, P2 velocity converges at order 3 in L2 and 2 in H1."""
    sizes = np.array([4, 8, 16])
    errors = np.array([_manufactured_errors(n) for n in sizes])
    h = 1.0 / sizes
    order_l2 = np.polyfit(np.log(h), np.log(errors[:, 0]), 1)[0]
    order_h1 = np.polyfit(np.log(h), np.log(errors[:, 1]), 1)[0]
    assert order_l2 == pytest.approx(3.0, abs=0.25)
    assert order_h1 == pytest.approx(2.0, abs=0.2)


def test_non_convergence_raises_with_the_residuals():
    problem = layer_problem(Rheology(law="constant", eta=1.0), 30.0, 0.1, 2, 4,
                            AlgorithmSettings(r=1.0, increment_tol=1e-12, max_iterations=3))
    with pytest.raises(ConvergenceError, match="did not converge in 3 iterations") as err:
        problem.solve()
    assert err.value.result.iterations == 3 and not err.value.result.converged


def test_unknown_boundary_tag_is_rejected():
    msh, tags = meshes.rectangle(1.0, 1.0, 2, 2)
    with pytest.raises(ParameterError, match=r"boundary_conditions\[9\]"):
        ViscoplasticProblem(msh, tags, Rheology(), {9: NoSlip()}, density=RHO, gravity=(0.0, -G))


@pytest.mark.parametrize("missing, message", [
    ("density", r"density = None: required keyword argument: pass the material density rho in kg/m\^3"),
    ("gravity", r"gravity = None: required keyword argument: pass the body acceleration \(f_x, f_y\) in m/s\^2"),
])
def test_density_and_gravity_are_required_and_the_message_names_the_units(missing, message):
    """The generic problem has no silent material: each of density and gravity must be given."""
    msh, tags = meshes.rectangle(1.0, 1.0, 2, 2)
    given = {"density": RHO, "gravity": (0.0, -G)}
    del given[missing]
    with pytest.raises(ParameterError, match=message):
        ViscoplasticProblem(msh, tags, Rheology(), {meshes.BOTTOM: NoSlip()}, **given)


@pytest.mark.parametrize("lid_last", [True, False], ids=["lid-last", "lid-first"])
def test_at_a_node_shared_by_two_dirichlet_parts_the_part_listed_last_wins(lid_last):
    """The lid's corners (0, 1) and (1, 1) move with the lid if it is listed last, stay fixed if first."""
    msh, tags = meshes.rectangle(1.0, 1.0, 4, 4)
    walls = {meshes.LEFT: NoSlip(), meshes.RIGHT: NoSlip(), meshes.BOTTOM: NoSlip()}
    lid = {meshes.TOP: Velocity((1.0, 0.0))}
    problem = ViscoplasticProblem(msh, tags, Rheology(law="bingham", eta=1.0, kappa0=0.0),
                                  {**walls, **lid} if lid_last else {**lid, **walls},
                                  density=1.0, gravity=(0.0, 0.0),
                                  settings=AlgorithmSettings(r=1.0, increment_tol=1e-12, max_iterations=2,
                                                             raise_on_failure=False))
    problem.solve()
    xy, u = velocity_at_nodes(problem)
    corners = np.isclose(xy[:, 1], 1.0) & (np.isclose(xy[:, 0], 0.0) | np.isclose(xy[:, 0], 1.0))
    inside_lid = np.isclose(xy[:, 1], 1.0) & ~corners
    assert corners.sum() == 2 and inside_lid.sum() == 7
    np.testing.assert_array_equal(u[corners], [[1.0, 0.0]] * 2 if lid_last else [[0.0, 0.0]] * 2)
    np.testing.assert_array_equal(u[inside_lid], [[1.0, 0.0]] * 7)


def _cavity(speed, settings, lid=True):
    msh, tags = meshes.rectangle(1.0, 1.0, 8, 8)
    conditions = {meshes.TOP: Velocity((speed, 0.0))} if lid else {meshes.TOP: NoSlip()}
    conditions.update({meshes.LEFT: NoSlip(), meshes.RIGHT: NoSlip(), meshes.BOTTOM: NoSlip()})
    return ViscoplasticProblem(msh, tags, Rheology(law="bingham", eta=1.0, kappa0=2.0 * speed), conditions,
                               density=1.0, gravity=(0.0, 0.0), settings=settings)


@pytest.mark.parametrize("speed", [1e-4, 1.0, 30.0])
def test_without_gravity_the_convergence_floors_come_from_the_lid_speed(speed):
    """A Bingham cavity at Bn = 2 is the same flow at every lid speed: u / U and the iterations do not depend on U."""
    settings = AlgorithmSettings(r=10.0, increment_tol=1e-5)
    problem = _cavity(speed, settings)
    assert problem.velocity_scale == speed and problem.strain_rate_scale == speed
    result = problem.solve()
    reference = _cavity(1.0, settings)
    reference_result = reference.solve()
    assert abs(result.iterations - reference_result.iterations) <= 2
    np.testing.assert_allclose(problem.u.x.array / speed, reference.u.x.array, atol=1e-6)


def test_without_gravity_or_a_prescribed_speed_the_velocity_scale_is_required():
    with pytest.raises(ParameterError, match="settings.velocity_scale = None: gravity is zero"):
        _cavity(1.0, AlgorithmSettings(r=10.0), lid=False)
    problem = _cavity(1.0, AlgorithmSettings(r=10.0, velocity_scale=0.5), lid=False)
    assert problem.velocity_scale == 0.5 and problem.strain_rate_scale == 0.5

"""The friction augmentation r_f: the spectral rule's limits, and a solution that does not depend on r_f (issue 15)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import ufl

from solver import CoulombFriction, Rheology, Traction, ViscoplasticProblem, gravity_vector
from solver.alg import friction_rules
from solver.alg.augmentation import spectral_friction_augmentation
from solver.collapse.scenario import COLLAPSE_ALGORITHM
from solver.mesh import simple as meshes
from solver.physics.parameters import TABLE1

RHO, G, DT, R = TABLE1["rho"], TABLE1["g"], 1e-3, 100.0


@pytest.mark.unit
@pytest.mark.parametrize("condition_r_f, settings_r_f, rule, augmentation, expected", [
    (50.0, None, "spectral", "local", ("FixedFrictionAugmentation", 50.0)),
    (None, 70.0, "spectral", "local", ("FixedFrictionAugmentation", 70.0)),
    (50.0, 70.0, "volume", "uniform", ("FixedFrictionAugmentation", 50.0)),   # the condition's first
    (None, None, "spectral", "uniform", ("SpectralFrictionAugmentation", None)),
    (None, None, "volume", "local", ("LocalVolumeFrictionAugmentation", None)),
    (None, None, "volume", "uniform", ("VolumeFrictionAugmentation", None)),
])
def test_one_rule_of_r_f_per_part_from_the_condition_then_the_settings(condition_r_f, settings_r_f, rule,
                                                                         augmentation, expected):
    """The condition's r_f, else the settings' r_f, else the settings' rule; a uniform rule's value for
    r = 100 Pa s on 2 mm facets: the given one or r / h_b = 50 000 Pa s/m."""
    condition = CoulombFriction(mu=0.5, r_f=condition_r_f)
    settings = dataclasses.replace(COLLAPSE_ALGORITHM, r_f=settings_r_f, friction_augmentation=rule,
                                   augmentation=augmentation)
    chosen = friction_rules.friction_augmentation_for(condition, settings)
    assert type(chosen).__name__ == expected[0]
    assert chosen.local == (expected[0] in ("SpectralFrictionAugmentation", "LocalVolumeFrictionAugmentation"))
    if not chosen.local:
        assert chosen.uniform_value(R, 0.002) == pytest.approx(expected[1] or R / 0.002, rel=1e-15)


@pytest.mark.unit
def test_the_spectral_rule_under_deep_material_is_the_geometric_mean_of_its_extreme_curvatures():
    """Depth -> infinity: r_f = mu_r sqrt(q_0 q_1), q_0^2 = rho/(mu_r dt), q_1^2 = (pi/h_b)^2 + q_0^2, to 1e-12;
    at the paper's 3.3 mm facets and 1 ms steps 0.68 r/h_b (20 640 Pa s/m)."""
    mu_r, h_b = R / 2, 0.0033
    q0 = np.sqrt(RHO / (mu_r * DT))
    q1 = np.hypot(np.pi / h_b, q0)
    deep = spectral_friction_augmentation(R, RHO, DT, h_b, np.inf)
    assert deep == pytest.approx(mu_r * np.sqrt(q0 * q1), rel=1e-12)
    assert deep == pytest.approx(20643.3, rel=1e-5)


@pytest.mark.unit
def test_under_a_film_the_spectral_rule_is_the_films_own_block_stiffness_against_its_shortest_mode():
    """Depth d -> 0: r_f -> sqrt(rho d/dt * mu_r q_1^2 d) (the block motion's rho d/dt against the shortest
    mode's mu_r q_1^2 d) to 1e-6 at d = 1e-7 m; r_f never decreases with d and reaches the deep value."""
    mu_r, h_b, d = R / 2, 0.0125, 1e-7
    q1_squared = (np.pi / h_b) ** 2 + RHO / (mu_r * DT)
    film = spectral_friction_augmentation(R, RHO, DT, h_b, d)
    assert film == pytest.approx(np.sqrt(RHO * d / DT * mu_r * q1_squared * d), rel=1e-6)
    depths = np.geomspace(1e-6, 1.0, 40)
    values = spectral_friction_augmentation(R, RHO, DT, h_b, depths)
    assert np.all(np.diff(values) >= 0) and values[0] < 1e-3 * values[-1]
    assert values[-1] < spectral_friction_augmentation(R, RHO, DT, h_b, np.inf) * (1 + 1e-12)


def sliding_layer_step(rule, H=0.004, nx=12, ny=2, length=0.04, u0=0.3):
    """One step, iterated to increments of 1e-9, of a 4 mm layer (eta = 1) sliding at ``u0`` m/s on a 16 deg
    Coulomb bed, on a mesh whose interior nodes are shifted along the bed (facets of unequal length)."""
    msh, tags = meshes.rectangle(length, H, nx, ny)
    x = msh.geometry.x
    inner = (x[:, 0] > 1e-12) & (x[:, 0] < length - 1e-12)
    x[inner, 0] += 0.3 * (length / nx) * np.sin(7.3 * np.pi * x[inner, 0] / length) * np.cos(3.1 * x[inner, 1] / H)
    theta = np.deg2rad(16.0)
    y = ufl.SpatialCoordinate(msh)[1]
    p, tau = RHO * G * np.cos(theta) * (H - y), RHO * G * np.sin(theta) * (H - y)
    conditions = {meshes.LEFT: Traction(ufl.as_vector([p, -tau])), meshes.RIGHT: Traction(ufl.as_vector([-p, tau])),
                  meshes.BOTTOM: CoulombFriction(mu=TABLE1["mu_b"], eta_f=TABLE1["eta_f"])}
    # the uniform r (so that "volume" is one r_f) and the paper's increments
    settings = dataclasses.replace(COLLAPSE_ALGORITHM, friction_augmentation=rule, increment_tol=1e-9, min_iterations=1,
                                   max_iterations=5000, raise_on_failure=False, augmentation="uniform",
                                   stopping="increments", accelerator="none")
    problem = ViscoplasticProblem(msh, tags, Rheology(law="constant", eta=1.0), conditions, density=RHO,
                                  gravity=gravity_vector(16.0, G), dt=DT, settings=settings)
    start = np.zeros(problem.u_old.x.array.size)
    start[0::2] = u0
    problem.set_previous_velocity(start)
    problem.u.x.array[:] = start
    problem.solve()
    return problem.u.x.array.copy(), problem.coulomb_parts[0].r_f.copy()


@pytest.mark.verification
def test_a_facet_by_facet_r_f_does_not_change_the_solution():
    """The converged step with the spectral r_f (13 000-22 000 Pa s/m from facet to facet) equals the one with
    the uniform r / h_b to 1e-7 m/s (measured 1.2e-8).  With the nodal r_f on the consistent boundary mass in
    the rhs (the code before this test), the r_f terms of (31) did not cancel at u_T = delta: 0.10 m/s."""
    uniform, r_f_uniform = sliding_layer_step("volume")
    spectral, r_f_spectral = sliding_layer_step("spectral")
    assert np.ptp(r_f_uniform) == 0.0 and np.ptp(r_f_spectral) > 0.3 * r_f_spectral.mean()
    assert np.abs(spectral - uniform).max() < 1e-7


@pytest.mark.unit
def test_every_choice_of_the_settings_has_its_class():
    """The registries of the strategies cover the settings' choices exactly (a new choice cannot fall through
    to another's class)."""
    import itertools

    from solver.alg import acceleration, settings
    from solver.alg.problem import STEP_SOLVER_CLASSES
    assert set(friction_rules.RULE_CLASSES) == set(itertools.product(settings.FRICTION_AUGMENTATIONS,
                                                                      settings.AUGMENTATIONS))
    assert set(acceleration.ACCELERATOR_CLASSES) == set(acceleration.ACCELERATORS)
    assert set(STEP_SOLVER_CLASSES) == set(settings.STEP_SOLVERS)

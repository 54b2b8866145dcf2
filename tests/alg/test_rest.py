"""A resting mass stays at rest, and a sliding film stops when it should (issue 15).

A uniform layer on a Coulomb bed (the collapse's bed, mu_b = 0.48) with the
exact lithostatic traction on its sides, time-stepped by backward Euler with
the collapse's ALG settings (:data:`~solver.collapse.scenario.COLLAPSE_ALGORITHM`).
At rest every stress is linear in y and within the yield limit except at the
free surface, where both vanish: the discrete yield margin is zero there.
"""
import dataclasses

import numpy as np
import pytest
import ufl

from solver import CoulombFriction, Rheology, Traction, ViscoplasticProblem, gravity_vector
from solver.collapse.scenario import COLLAPSE_ALGORITHM
from solver.mesh import simple as meshes
from solver.physics.parameters import TABLE1

pytestmark = pytest.mark.verification

RHO, G, MU_B, DT = TABLE1["rho"], TABLE1["g"], TABLE1["mu_b"], 1e-3
RHEOLOGIES = {"mu_i": Rheology(law="mu_i"), "eta1": Rheology(law="constant", eta=1.0)}


def layer(rheology, theta_deg, H, nx, ny, length, **settings):
    """One backward-Euler step of a layer on a Coulomb bed, with the collapse's settings (changed by ``settings``)."""
    msh, tags = meshes.rectangle(length, H, nx, ny)
    theta = np.deg2rad(theta_deg)
    y = ufl.SpatialCoordinate(msh)[1]
    p, tau = RHO * G * np.cos(theta) * (H - y), RHO * G * np.sin(theta) * (H - y)
    conditions = {meshes.LEFT: Traction(ufl.as_vector([p, -tau])), meshes.RIGHT: Traction(ufl.as_vector([-p, tau])),
                  meshes.BOTTOM: CoulombFriction(mu=MU_B, eta_f=TABLE1["eta_f"])}
    return ViscoplasticProblem(msh, tags, rheology, conditions, density=RHO, gravity=gravity_vector(theta_deg, G),
                               dt=DT, settings=dataclasses.replace(COLLAPSE_ALGORITHM, **settings))


def settle(problem):
    """Solve the first step from u = 0 and sigma' = 0 tightly: the stress of the resting layer."""
    default = problem.settings
    problem.settings = dataclasses.replace(default, residual_tol=1e-12, increment_tol=1e-12, min_iterations=1,
                                           max_iterations=20000,
                                           raise_on_failure=False)
    problem.solve()
    problem.settings = default
    problem.u.x.array[:] = 0.0
    problem.accept_step()


def largest_speed_over_steps(problem, steps, seed=1e-12):
    """Seed u^{k-1} with noise of ``seed`` m/s, run ``steps`` steps; return the largest max |u| (m/s)."""
    problem.set_previous_velocity(seed * np.random.default_rng(0).standard_normal(problem.u_old.x.array.size))
    largest = 0.0
    for _ in range(steps):
        problem.solve()
        problem.accept_step()
        largest = max(largest, float(np.abs(problem.u.x.array).max()))
    return largest


@pytest.mark.parametrize("step_solver", ["alg", "newton"])
@pytest.mark.parametrize("theta_deg", [0.0, 16.0])
@pytest.mark.parametrize("law", sorted(RHEOLOGIES))
def test_a_layer_at_rest_stays_at_rest_for_500_steps(law, theta_deg, step_solver):
    """H = 2 cm, 1 cm elements, seeded with 1e-12 m/s: max |u| stays below 1e-8 m/s (the paper's scheme: 3.6e-2),
    with either step solver."""
    problem = layer(RHEOLOGIES[law], theta_deg, 0.02, 4, 2, 0.04, step_solver=step_solver)
    settle(problem)
    assert largest_speed_over_steps(problem, 500) < 1e-8


def test_with_the_multipliers_at_the_vertices_a_layer_at_rest_creeps():
    """The paper's scheme (local step at the vertices): the same layer creeps (measured 3.6e-2 m/s after 300 steps)."""
    problem = layer(RHEOLOGIES["mu_i"], 16.0, 0.02, 4, 2, 0.04, multiplier_points="vertices")
    settle(problem)
    assert largest_speed_over_steps(problem, 100) > 1e-3


@pytest.mark.parametrize("step_solver", ["alg", "newton"])
def test_a_film_one_element_thick_stays_at_rest(step_solver):
    """A 2 mm film, one element thick (16 deg, mu(I)): max |u| stays below 1e-8 m/s for 500 steps."""
    problem = layer(RHEOLOGIES["mu_i"], 16.0, 0.002, 4, 1, 0.008, step_solver=step_solver)
    settle(problem)
    assert largest_speed_over_steps(problem, 500) < 1e-8


@pytest.mark.parametrize("step_solver", ["alg", "newton"])
@pytest.mark.parametrize("law", sorted(RHEOLOGIES))
def test_a_sliding_film_stops_at_the_exact_time(law, step_solver):
    """A 2 mm film sliding at 0.3 m/s stops at t = u0 / (g (mu_b cos - sin)) = 0.1646 s within 2 %, and stays.

    "Stopped" is max |u| below the velocity that the stopping rule resolves in one step, an unbalanced
    acceleration of residual_tol g over dt (1e-4 m/s with the collapse's residual_tol = 1e-2 and dt = 1 ms): a
    step solved to its residuals leaves velocities of that order (measured 1e-5 to 5e-5 m/s after the stop).  Measured:
    stopped at 0.166 s for both laws (0.165 s with the paper's increments and 60 iterations per step), with
    either step solver.
    """
    theta = np.deg2rad(16.0)
    u0 = 0.3
    stop_exact = u0 / (G * (MU_B * np.cos(theta) - np.sin(theta)))
    problem = layer(RHEOLOGIES[law], 16.0, 0.002, 4, 1, 0.008, step_solver=step_solver)
    start = np.zeros(problem.u_old.x.array.size)
    start[0::2] = u0
    problem.set_previous_velocity(start)
    resolved = problem.acceleration_tolerance * DT if problem.settings.stopping == "residuals" else 1e-6
    t, stopped, default, after = 0.0, None, problem.settings, []
    # the first step builds the stress from sigma' = 0: solved tightly, as in settle()
    problem.settings = dataclasses.replace(default, residual_tol=1e-10, increment_tol=1e-10, max_iterations=20000,
                                           raise_on_failure=False)
    while t < 1.5 * stop_exact and len(after) < 20:
        problem.solve()
        problem.settings = default
        problem.accept_step()
        t += DT
        speed = np.abs(problem.u.x.array).max()
        if stopped is None and speed < resolved:
            stopped = t
        elif stopped is not None:
            after.append(speed)
    assert stopped is not None
    assert abs(stopped - stop_exact) / stop_exact < 0.02
    assert max(after) < resolved


def test_a_tenth_of_a_millimetre_film_gets_its_friction_with_the_spectral_r_f():
    """A 0.05 mm film (cells 250 times longer than thick) sliding at 0.3 m/s.  In the paper's scheme (60
    iterations per step, uniform r): with the spectral r_f its velocity after 60 steps
    equals the converged one (r = 1 Pa s, increments of 1e-8) to 0.1 %; with the paper's r_f = r / h_b it is
    38 % too fast (measured 0.238 against 0.1725 m/s).  The collapse's default (steps solved to their
    residuals, local r, spectral r_f) also gives it to 0.1 %."""
    def velocity_after(steps, **settings):
        # the first step builds the stress from sigma' = 0 and may end at max_iterations: not raised
        problem = layer(RHEOLOGIES["mu_i"], 16.0, 5e-5, 4, 1, 0.05, raise_on_failure=False, **settings)
        start = np.zeros(problem.u_old.x.array.size)
        start[0::2] = 0.3
        problem.set_previous_velocity(start)
        for _ in range(steps):
            problem.solve()
            problem.accept_step()
        return float(problem.u.x.array[0::2].mean())

    paper = dict(stopping="increments", increment_tol=1e-3, min_iterations=60, augmentation="uniform",
                 accelerator="none")
    # the reference: r = 1 Pa s (the film's scale), iterated to relative increments of 1e-8
    converged = velocity_after(60, **{**paper, "r": 1.0, "increment_tol": 1e-8, "min_iterations": 1,
                                      "max_iterations": 20000})
    # the spectral r_f of its facets (135 Pa s/m): measured 6e-7 off
    assert velocity_after(60, **paper, friction_augmentation="spectral") == pytest.approx(converged, rel=1e-3)
    assert velocity_after(60, **paper, friction_augmentation="volume") > 1.3 * converged
    assert velocity_after(60) == pytest.approx(converged, rel=1e-3)

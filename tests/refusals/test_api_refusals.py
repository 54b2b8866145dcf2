"""Refusal corpus: the Python API checks its arguments when an object is built.

Each bad argument of ViscoplasticProblem, of a boundary condition, of the
rheology, of the settings or of a Scenario is refused at construction by a
ParameterError of one line naming the argument, its value and the rule (an
unknown keyword of a plain class: Python's TypeError naming it) -- not by an
AttributeError or a UFL error from deep in the set-up, nor by a solve that
runs to max_iterations on NaN residuals.  Nothing here writes a file.
"""
import functools
import math

import numpy as np
import pytest
import ufl
from dolfinx import mesh as dmesh

from refusal_corpus import refused_call
from solver import (AlgorithmSettings, CoulombFriction, NoSlip, ParameterError, Rheology, Traction, Velocity,
                    ViscoplasticProblem, gravity_vector)
from solver.collapse.scenario import Scenario
from solver.mesh import simple as meshes

pytestmark = pytest.mark.unit

WALLS = {meshes.LEFT: NoSlip(), meshes.RIGHT: NoSlip(), meshes.BOTTOM: NoSlip()}


@functools.lru_cache(maxsize=None)
def _mesh():
    return meshes.rectangle(1.0, 1.0, 2, 2)


def _problem(**changes):
    """A lid-driven Bingham cavity on a 2 x 2 mesh without gravity, with ``changes`` to its arguments."""
    msh, tags = _mesh()
    arguments = dict(mesh=msh, facet_tags=tags, rheology=Rheology(law="bingham", eta=1.0),
                     boundary_conditions={**WALLS, meshes.TOP: Velocity((1.0, 0.0))}, density=1.0,
                     gravity=(0.0, 0.0), settings=AlgorithmSettings(r=1.0))
    arguments.update(changes)
    positional = [arguments.pop(key) for key in ("mesh", "facet_tags", "rheology", "boundary_conditions")]
    return lambda: ViscoplasticProblem(*positional, **arguments)


def _lazy(make):
    """``make`` called when the case runs (a mesh or tags built only then)."""
    return lambda: make()()


def _vertex_tags():
    msh, _ = _mesh()
    return _problem(facet_tags=dmesh.meshtags(msh, 0, np.array([0], dtype=np.int32), np.array([1], dtype=np.int32)))


def _nan_callable_lid():
    lid = Velocity(lambda x: np.full((2, x.shape[1]), np.nan))
    return _problem(boundary_conditions={**WALLS, meshes.TOP: lid})


#: case -> (the call, the exception, what its message must name)
CASES = {
    # ViscoplasticProblem(...)
    "problem_settings_a_dict": (_lazy(lambda: _problem(settings={"residual_tol": 1e-3})), ParameterError,
                                ["settings = {'residual_tol': 0.001}", "AlgorithmSettings"]),
    "problem_mesh_none": (_lazy(lambda: _problem(mesh=None)), ParameterError, ["mesh = None", "dolfinx.mesh.Mesh"]),
    "problem_relaxation_a_number": (_lazy(lambda: _problem(normal_stress_relaxation=0.5)), ParameterError,
                                    ["normal_stress_relaxation = 0.5", "omega_n()"]),
    "problem_gravity_a_word": (_lazy(lambda: _problem(gravity="down")), ParameterError,
                               ["gravity = 'down'", "two finite numbers (m/s^2)"]),
    "problem_gravity_nan": (_lazy(lambda: _problem(gravity=(math.nan, -9.81))), ParameterError, ["gravity", "nan"]),
    "problem_gravity_three_numbers": (_lazy(lambda: _problem(gravity=(0.0, 0.0, -9.81))), ParameterError,
                                      ["gravity = (0.0, 0.0, -9.81)"]),
    "problem_gravity_strings": (_lazy(lambda: _problem(gravity=("0", "-9.81"))), ParameterError, ["gravity"]),
    "problem_density_missing": (_lazy(lambda: _problem(density=None)), ParameterError,
                                ["density = None", "required keyword argument"]),
    "problem_density_negative": (_lazy(lambda: _problem(density=-1550.0)), ParameterError,
                                 ["density = -1550.0", "> 0"]),
    "problem_density_infinite": (_lazy(lambda: _problem(density=math.inf)), ParameterError, ["density = inf"]),
    "problem_dt_zero": (_lazy(lambda: _problem(dt=0.0)), ParameterError, ["dt = 0.0", "> 0"]),
    "problem_dt_nan": (_lazy(lambda: _problem(dt=math.nan)), ParameterError, ["dt = nan"]),
    "problem_facet_tags_none": (_lazy(lambda: _problem(facet_tags=None)), ParameterError,
                                ["facet_tags = None", "MeshTags"]),
    "problem_facet_tags_of_vertices": (_lazy(_vertex_tags), ParameterError, ["facet_tags.dim = 0"]),
    "problem_rheology_a_dict": (_lazy(lambda: _problem(rheology={"law": "mu_i"})), ParameterError,
                                ["rheology = {'law': 'mu_i'}", "solver.Rheology"]),
    "problem_body_force_a_tuple": (_lazy(lambda: _problem(body_force=(1.0, 0.0))), ParameterError,
                                   ["body_force", "UFL vector expression"]),
    "problem_conditions_a_list": (_lazy(lambda: _problem(boundary_conditions=[NoSlip()])), ParameterError,
                                  ["boundary_conditions", "must be a dict"]),
    "problem_condition_tag_a_word": (_lazy(lambda: _problem(boundary_conditions={"top": NoSlip()})),
                                     ParameterError, ["boundary_conditions['top']", "integer facet tag"]),
    "problem_condition_a_word": (_lazy(lambda: _problem(boundary_conditions={meshes.TOP: "no slip"})),
                                 ParameterError, ["boundary_conditions[4] = 'no slip'", "must be one of"]),
    "problem_condition_unknown_tag": (_lazy(lambda: _problem(boundary_conditions={9: NoSlip()})), ParameterError,
                                      ["boundary_conditions[9]", "not in the mesh's facet tags"]),
    "problem_callable_lid_nan": (_lazy(_nan_callable_lid), ParameterError,
                                 ["boundary_conditions[4].value", "NaN or infinity"]),
    "problem_unknown_keyword": (_lazy(lambda: _problem(tolerance=1e-3)), TypeError, ["tolerance"]),
    # boundary conditions
    "velocity_a_word": (lambda: Velocity("fast"), ParameterError, ["Velocity.value = 'fast'", "(m/s)"]),
    "velocity_nan": (lambda: Velocity((math.nan, 0.0)), ParameterError, ["Velocity.value = (nan, 0.0)"]),
    "velocity_infinite": (lambda: Velocity(np.array([math.inf, 0.0])), ParameterError, ["Velocity.value", "inf"]),
    "velocity_three_numbers": (lambda: Velocity((1.0, 0.0, 0.0)), ParameterError, ["Velocity.value = (1.0, 0.0, 0.0)"]),
    "velocity_a_bool": (lambda: Velocity((True, 0.0)), ParameterError, ["Velocity.value = (True, 0.0)"]),
    "traction_three_numbers": (lambda: Traction((1, 2, 3)), ParameterError,
                               ["Traction.value = (1, 2, 3)", "(Pa)", "UFL vector expression"]),
    "traction_a_word": (lambda: Traction("up"), ParameterError, ["Traction.value = 'up'"]),
    "traction_ufl_3d": (lambda: Traction(ufl.as_vector([1.0, 2.0, 3.0])), ParameterError,
                        ["Traction.value", "shape is (3,)"]),
    "traction_nan": (lambda: Traction((0.0, math.nan)), ParameterError, ["Traction.value = (0.0, nan)"]),
    "coulomb_mu_negative": (lambda: CoulombFriction(mu=-0.1), ParameterError, ["mu = -0.1", ">= 0"]),
    "coulomb_mu_nan": (lambda: CoulombFriction(mu=math.nan), ParameterError, ["mu = nan"]),
    "coulomb_mu_a_string": (lambda: CoulombFriction(mu="0.48"), ParameterError, ["mu = '0.48'"]),
    "coulomb_eta_f_zero": (lambda: CoulombFriction(mu=0.48, eta_f=0.0), ParameterError, ["eta_f = 0.0", "> 0"]),
    "coulomb_r_f_negative": (lambda: CoulombFriction(mu=0.48, r_f=-1.0), ParameterError, ["r_f = -1.0"]),
    # rheology, Table 1's gravity, settings
    "rheology_unknown_law": (lambda: Rheology(law="mu(I)"), ParameterError, ["law = 'mu(I)'", "must be one of"]),
    "rheology_eta_min_nan": (lambda: Rheology(eta_min=math.nan), ParameterError, ["eta_min = nan", "finite"]),
    "rheology_k_negative": (lambda: Rheology(k=-0.035), ParameterError, ["k = -0.035", "> 0"]),
    "rheology_mu_s_a_bool": (lambda: Rheology(mu_s=True), ParameterError, ["mu_s = True", "must be a number"]),
    "rheology_eta_zero": (lambda: Rheology(law="constant", eta=0.0), ParameterError, ["eta = 0.0"]),
    "rheology_unknown_keyword": (lambda: Rheology(viscosity=1.0), TypeError, ["viscosity"]),
    "gravity_vector_theta_90": (lambda: gravity_vector(90.0), ParameterError, ["theta = 90.0", "(-90, 90)"]),
    "gravity_vector_theta_a_bool": (lambda: gravity_vector(True), ParameterError, ["theta = True"]),
    "gravity_vector_g_negative": (lambda: gravity_vector(16.0, g=-9.81), ParameterError, ["g = -9.81"]),
    "settings_tol_nan": (lambda: AlgorithmSettings(residual_tol=math.nan), ParameterError, ["residual_tol = nan", "finite"]),
    "settings_max_iterations_zero": (lambda: AlgorithmSettings(max_iterations=0), ParameterError,
                                     ["max_iterations = 0", ">= 1"]),
    "settings_step_solver": (lambda: AlgorithmSettings(step_solver="newtonian"), ParameterError,
                             ["step_solver = 'newtonian'", "must be one of"]),
    "settings_relaxation_over_one": (lambda: AlgorithmSettings(pressure_relaxation=1.5), ParameterError,
                                     ["pressure_relaxation = 1.5", "(0, 1]"]),
    "settings_r_negative": (lambda: AlgorithmSettings(r=-1.0), ParameterError, ["r = -1.0", "> 0"]),
    # Scenario(...): the rules of a config entry (config/schema.yaml), then those between keys
    "scenario_theta_negative": (lambda: Scenario(theta=-45), ParameterError,
                                ["theta = -45", "must be a number >= 0 and < 90"]),
    "scenario_snapshot_times_over_the_cap": (lambda: Scenario(snapshot_times=[0.01 * (i + 1) for i in range(201)]),
                                             ParameterError, ["snapshot_times = 'list of 201 entries'",
                                                              "at most 200 numbers > 0"]),
    "scenario_unknown_key": (lambda: Scenario(viscosity=1.0), ParameterError,
                             ["viscosity = 1.0", "unknown scenario key"]),
    "scenario_tol_over_one": (lambda: Scenario(residual_tol=5.0), ParameterError, ["residual_tol = 5.0", "<= 1"]),
    "scenario_increment_tol_unused": (lambda: Scenario(increment_tol=1e-5), ParameterError,
                                      ["increment_tol = 1e-05", "unused by stopping = 'residuals'", "residual_tol"]),
    "scenario_retired_warm_start": (lambda: Scenario(warm_start="extrapolated"), ParameterError,
                                    ["warm_start = 'extrapolated'", "removed"]),
    "scenario_law_bingham": (lambda: Scenario(law="bingham"), ParameterError,
                             ["law = 'bingham'", "('constant', 'mu_i')"]),
    "scenario_mu_b_over_the_limit": (lambda: Scenario(mu_b=200.0), ParameterError, ["mu_b = 200.0", "<= 100"]),
    "scenario_size_pressure_negative": (lambda: Scenario(size_pressure=-1.0), ParameterError,
                                        ["size_pressure = -1.0", "> 0 or null"]),
    "scenario_snapshot_after_t_max": (lambda: Scenario(t_max=0.5, snapshot_times=[0.2, 0.9]), ParameterError,
                                      ["snapshot_times = [0.2, 0.9]", "t_max = 0.5 s"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_argument_is_refused_at_construction_naming_it(case):
    call, exception, names = CASES[case]
    error = refused_call(call, exception, names)
    assert len(str(error).splitlines()) == 1


def test_a_nan_lid_without_gravity_is_refused_for_its_nan_not_for_a_missing_velocity_scale():
    error = refused_call(_nan_callable_lid(), ParameterError, ["boundary_conditions[4].value"])
    assert "velocity_scale" not in str(error) and "gives NaN or infinity at 5 of the part's 5 nodes" in str(error)


def test_a_lid_whose_callable_is_nan_away_from_the_lid_is_accepted():
    """Only the part's nodes are checked: the data is interpolated on the whole space but used on the part."""
    lid = Velocity(lambda x: np.vstack([np.where(x[1] > 0.9, 2.0, np.nan), 0.0 * x[0]]))
    problem = _problem(boundary_conditions={**WALLS, meshes.TOP: lid})()
    assert problem.velocity_scale == 2.0


def test_the_good_counterparts_of_the_refused_arguments_are_accepted():
    problem = _problem(gravity=np.array([0.0, -9.81]), dt=1e-3, settings=None)()
    assert problem.gravity.tolist() == [0.0, -9.81] and problem.dt == 1e-3
    assert _problem(body_force=ufl.as_vector([1.0, 0.0]))().num_dofs > 0
    assert Velocity(np.array([1.0, 0.0])).value.tolist() == [1.0, 0.0]
    assert Traction((0, -1.0)).value == (0, -1.0) and Traction(ufl.as_vector([0.0, -1.0])).value.ufl_shape == (2,)
    assert gravity_vector(np.float64(30.0))[0] == pytest.approx(9.81 / 2)
    assert Scenario(theta=16, snapshot_times=[0.01 * (i + 1) for i in range(200)]).theta == 16


def test_100000_snapshot_times_are_refused_by_the_cap_of_200():
    """The check was quadratic (29 s) and skipped the schema's cap of 200: the cap refuses them first."""
    refused_call(lambda: Scenario(snapshot_times=[1e-5 * (i + 1) for i in range(100_000)]), ParameterError,
                 ["snapshot_times = 'list of 100000 entries'", "at most 200"])


def test_a_nan_velocity_set_later_is_refused_naming_it():
    """set_boundary_velocity obeys Velocity's rules: a NaN would run the iteration to max_iterations on NaN."""
    problem = _problem()()
    refused_call(lambda: problem.set_boundary_velocity(meshes.TOP, (np.nan, 0.0)), ParameterError,
                 ["Velocity.value", "finite"])

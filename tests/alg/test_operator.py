"""The step-1 operator: the matrix built from A0 is DOLFINx's assembly with boundary conditions bit for bit,
and the LDL^T solution is LU's to round-off."""
import dataclasses

import numpy as np
import pytest
from dolfinx.fem import petsc as fem_petsc

from solver import AlgorithmSettings, CoulombFriction, NoSlip, Rheology, Velocity, ViscoplasticProblem, meshes

pytestmark = pytest.mark.unit


def cavity_with_friction(factorisation, nx=6):
    """A box with Coulomb walls and a no-slip bed under gravity (both kinds of constraint, a reaction)."""
    mesh, tags = meshes.rectangle(0.2, 0.1, nx, nx)
    problem = ViscoplasticProblem(
        mesh, tags, Rheology(), {meshes.LEFT: CoulombFriction(mu=0.18), meshes.RIGHT: CoulombFriction(mu=0.18),
                                 meshes.BOTTOM: NoSlip()},
        density=1550.0, gravity=(0.0, -9.81), dt=1e-3,
        settings=AlgorithmSettings(r=100.0, tol=1e-8, factorisation=factorisation))
    return problem


def test_the_operator_from_a0_is_the_assembly_with_boundary_conditions_bit_for_bit():
    problem = cavity_with_friction("ldlt")
    operator = problem.operator
    reference = fem_petsc.assemble_matrix(operator.form, bcs=operator._constraints.bcs)
    reference.assemble()
    ours = operator.A.getValuesCSR()
    theirs = reference.getValuesCSR()
    for a, b in zip(ours, theirs):
        assert np.array_equal(a, b)
    reference.destroy()


def test_ldlt_and_lu_give_the_same_solve_to_round_off():
    results = {}
    for factorisation in ("lu", "ldlt"):
        problem = cavity_with_friction(factorisation)
        result = problem.solve()
        results[factorisation] = (problem.u.x.array.copy(), problem.p.x.array.copy(), result.iterations,
                                  problem.operator.factor_info())
        problem.destroy()
    (u_lu, p_lu, n_lu, lu), (u_ldlt, p_ldlt, n_ldlt, ldlt) = results["lu"], results["ldlt"]
    assert (lu["kind"], ldlt["kind"]) == ("lu", "cholesky")
    assert ldlt["entries"] < 0.7 * lu["entries"]          # measured 0.55 on the paper's mesh
    assert n_lu == n_ldlt
    assert np.abs(u_ldlt - u_lu).max() <= 1e-12      # m/s (the column is at rest: |u| ~ 1e-16)
    assert np.abs(p_ldlt - p_lu).max() <= 1e-9 * np.abs(p_lu).max()


def test_an_undetermined_pressure_is_fixed_by_its_mean_with_ldlt():
    mesh, tags = meshes.rectangle(1.0, 1.0, 8, 8)
    solutions = []
    for factorisation in ("lu", "ldlt"):
        problem = ViscoplasticProblem(
            mesh, tags, Rheology(law="constant", eta=1.0, mu_s=0.0, kappa0=2.0),
            {meshes.LEFT: NoSlip(), meshes.RIGHT: NoSlip(), meshes.BOTTOM: NoSlip(),
             meshes.TOP: Velocity((1.0, 0.0))},
            density=1.0, gravity=(0.0, 0.0),
            settings=AlgorithmSettings(r=10.0, tol=1e-4, factorisation=factorisation))
        assert not problem.pressure_is_determined
        problem.solve()
        solutions.append((problem.u.x.array.copy(), problem.p.x.array.copy()))
    (u_lu, p_lu), (u_ldlt, p_ldlt) = solutions
    assert np.abs(u_ldlt - u_lu).max() <= 1e-8
    assert np.abs(p_ldlt - p_lu).max() <= 1e-6 * np.abs(p_lu).max()


def test_the_factorisation_is_a_setting_with_a_rule():
    from solver.errors import ParameterError
    with pytest.raises(ParameterError, match="factorisation"):
        AlgorithmSettings(factorisation="qr")
    assert dataclasses.replace(AlgorithmSettings(), factorisation="lu").factorisation == "lu"

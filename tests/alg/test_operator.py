"""The step-1 operator: the matrix built from A0 is DOLFINx's assembly with boundary conditions bit for bit,
the LDL^T solution is LU's to round-off, and a failed factorisation is an error with MUMPS' code."""
import dataclasses

import numpy as np
import pytest
from dolfinx.fem import petsc as fem_petsc

from solver.alg.operator import Step1Operator
from solver.errors import FactorisationError
from solver import AlgorithmSettings, CoulombFriction, NoSlip, Rheology, Velocity, ViscoplasticProblem, meshes

pytestmark = pytest.mark.unit


def cavity_with_friction(factorisation, nx=6):
    """A box with Coulomb walls and a no-slip bed under gravity (both kinds of constraint, a reaction)."""
    mesh, tags = meshes.rectangle(0.2, 0.1, nx, nx)
    problem = ViscoplasticProblem(
        mesh, tags, Rheology(), {meshes.LEFT: CoulombFriction(mu=0.18), meshes.RIGHT: CoulombFriction(mu=0.18),
                                 meshes.BOTTOM: NoSlip()},
        density=1550.0, gravity=(0.0, -9.81), dt=1e-3,
        settings=AlgorithmSettings(r=100.0, increment_tol=1e-8, factorisation=factorisation))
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
            settings=AlgorithmSettings(r=10.0, increment_tol=1e-4, factorisation=factorisation))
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



class _Factor:
    """A MUMPS factor whose factorisation ran out of working space (INFOG(1) = -9), as PETSc leaves it."""

    def getMumpsInfog(self, i):
        return -9

    def getMumpsInfo(self, i):
        return 21421


class _FailedFactorisation:
    """A KSP and its PC whose set-up returned without an error from a failed MUMPS factorisation."""

    setups = 0

    def setUp(self):
        self.setups += 1

    def getPC(self):
        return self

    def getFactorMatrix(self):
        return _Factor()


class _Matrix:
    def getSize(self):
        return (7744, 7744)


@pytest.mark.unit
def test_a_failed_factorisation_that_petsc_does_not_report_is_a_factorisation_error_with_mumps_code():
    """Measured at t = 0.237 s of the mu_b = 4.8 collapse on 6.6 mm: the solve reported INFOG(1) = -3 (no
    factor); the factorisation's own code is -9 (working space), and the error says so."""
    operator = Step1Operator.__new__(Step1Operator)
    operator.ksp, operator.A = _FailedFactorisation(), _Matrix()
    with pytest.raises(FactorisationError, match=r"could not factorise the step-1 operator \(7744 dofs\): "
                                                 r"INFOG\(1\) = -9, INFO\(2\) = 21421 .*-9: workspace\)$"):
        operator._factorise()
    assert operator.ksp.setups == 1

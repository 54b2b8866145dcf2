r"""The linear algebra of step 1 (31)-(32): the operator, its factorisation and the back-substitutions.

Without the material derivative (the mesh moves with the material) the
step-1 operator

.. math::

    A = \begin{pmatrix} \rho/\Delta t\, M + r K_D + R_f & -B^T \\ -B & 0 \end{pmatrix}

(inertia, the augmented viscous term ``r D(u):D(v)``, the friction
augmentation ``r_f u_T v_T`` of the Coulomb parts, the pressure coupling)
depends only on the mesh geometry, ``dt``, ``r``, ``r_f`` and the Dirichlet
constraints.  It is assembled and factorised once per change of these, and
every ALG iteration is one back-substitution with a new right-hand side.

The operator is symmetric (indefinite: a saddle point), so it is factorised
as ``L D L^T`` by MUMPS (``factorisation = "ldlt"``, MUMPS ``SYM = 2`` through
PETSc's Cholesky interface): half the factor entries and flops of LU
(measured on the paper's initial mesh, 6 569 dofs: 443 k against 798 k
entries, 3.3e7 against 6.9e7 flops); the solutions agree with LU's to
round-off (``||A - A^T|| / ||A||`` is 1e-16 after assembly, and LDL^T reads
one triangle).  ``"lu"`` keeps the general factorisation for comparison.
MUMPS' symbolic analysis is reused as long as the sparsity pattern is
(every step between two remeshes).

Two matrices are kept: ``A`` with the Dirichlet rows and columns replaced
by the identity (the one factorised) and, when there are Coulomb parts,
``A0`` without them, whose residual ``A0 x - b`` at the constrained normal
dofs is the reaction that gives the normal stress of (34).  Only ``A0`` is
assembled; ``A`` is its copy with the constrained rows and columns zeroed
and a unit diagonal, which is what DOLFINx's assembly with boundary
conditions gives, bit for bit, at a fraction of the cost.
"""
from __future__ import annotations

import time

import numpy as np
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc
from scipy import sparse
from solver.errors import FactorisationError

#: PETSc preconditioner of each factorisation of :data:`solver.alg.settings.FACTORISATIONS` (MUMPS behind both).
PC_TYPES = {"ldlt": "cholesky", "lu": "lu"}


class Step1Operator:
    """``A``, ``A0``, the MUMPS factorisation of ``A`` (LDL^T, or LU: ``settings.factorisation``), the step-1
    vectors and the counts of the linear algebra.

    Args:
        bilinear_form: the compiled bilinear form of (31)-(32).
        linear_form: a compiled linear form on the same space (for the vector layout).
        constraints: :class:`~solver.alg.constraints.DirichletConstraints`,
            read at each use (its parts may move).
        reaction_dofs: the dofs where :meth:`reaction` is wanted (the normal
            velocity dofs of the Coulomb parts), or ``None``: no ``A0``.
        factorisation: a key of :data:`PC_TYPES`.

    Vectors: ``b_raw`` the unconstrained right-hand side (filled by the
    caller before :meth:`solve`), ``b`` the constrained one, ``x`` the
    solution, ``lifting`` ``-A g`` of the Dirichlet data ``g``.

    Attributes:
        linear_algebra: counts and total wall times (s) of the factorisations
            and back-substitutions, for the cost floor (assignable).
        factorisation_time: wall time (s) of the last assembly and factorisation.
    """

    def __init__(self, bilinear_form, linear_form, constraints, reaction_dofs=None, factorisation="ldlt"):
        self.form, self._constraints = bilinear_form, constraints
        with_reaction = reaction_dofs is not None and len(reaction_dofs) > 0
        self.A0 = fem_petsc.create_matrix(bilinear_form) if with_reaction else None
        # with A0, A is its copy (made at the first assembly: a copy keeps the pattern only once filled)
        self.A = None if with_reaction else fem_petsc.create_matrix(bilinear_form)
        self.reaction_dofs = np.asarray(reaction_dofs if with_reaction else [], dtype=np.int64)
        self._reaction_rows = None   # the rows of A0 at reaction_dofs (scipy CSR), per assembly
        self.b = fem_petsc.create_vector(linear_form)
        self.b_raw, self.x = self.b.duplicate(), self.b.duplicate()
        self.lifting = self.b.duplicate()
        self.ksp = PETSc.KSP().create(bilinear_form.mesh.comm)
        self.ksp.setType("preonly")
        self.ksp.getPC().setType(PC_TYPES[factorisation])
        self.ksp.getPC().setFactorSolverType("mumps")
        self.ksp.setErrorIfNotConverged(True)
        self.linear_algebra = dict(factorisations=0, factorisation_seconds=0.0,
                                   back_substitutions=0, back_substitution_seconds=0.0)
        self.factorisation_time = None

    def assemble_and_factorise(self):
        """Assemble ``A`` (and ``A0``), factorise ``A``, and re-assemble the lifting (timed, counted)."""
        t0 = time.perf_counter()
        bcs = self._constraints.bcs
        if self.A0 is None:
            self.A.zeroEntries()
            fem_petsc.assemble_matrix(self.A, self.form, bcs=bcs)
            self.A.assemble()
        else:
            self.A0.zeroEntries()
            fem_petsc.assemble_matrix(self.A0, self.form)
            self.A0.assemble()
            # A = A0 with the constrained rows and columns of the identity (one assembly, not two)
            if self.A is None:
                self.A = self.A0.duplicate(copy=True)
            else:
                self.A0.copy(self.A, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
            # the reaction is needed at a few hundred boundary dofs: keep only those rows of A0
            indptr, indices, data = self.A0.getValuesCSR()
            self._reaction_rows = sparse.csr_matrix((data, indices, indptr), shape=self.A0.getSize())[
                self.reaction_dofs]
            constrained = [bc.dof_indices()[0] for bc in bcs]
            rows = np.concatenate(constrained).astype(PETSc.IntType) if constrained else np.zeros(0, PETSc.IntType)
            self.A.zeroRowsColumns(rows, 1.0)
        self.ksp.setOperators(self.A)
        pc = self.ksp.getPC()
        pc.setFactorSetUpSolverType()
        if not self._constraints.pressure_is_determined:
            # pressure known up to a constant: let MUMPS detect the null pivot,
            # then the caller fixes the constant by a zero mean
            pc.getFactorMatrix().setMumpsIcntl(24, 1)
            pc.getFactorMatrix().setMumpsIcntl(25, 0)
        self._factorise()
        self.factorisation_time = time.perf_counter() - t0
        self.linear_algebra["factorisations"] += 1
        self.linear_algebra["factorisation_seconds"] += self.factorisation_time
        self.assemble_lifting()

    def _factorise(self):
        """MUMPS' factorisation of ``A`` (the operators set); a :class:`FactorisationError` if it fails."""
        try:
            self.ksp.setUp()
        except PETSc.Error as err:
            raise self._mumps_failure("factorise the step-1 operator", err) from None
        # PETSc can return from a failed MUMPS factorisation without an error, and the solve then meets
        # INFOG(1) = -3 ("no factorisation"); MUMPS' own code says why (measured: -9, working space, at
        # t = 0.237 s of the mu_b = 4.8 collapse on 6.6 mm after fold cuts and touchdowns, on every remedy)
        if self.ksp.getPC().getFactorMatrix().getMumpsInfog(1) < 0:
            raise self._mumps_failure("factorise the step-1 operator", None)

    def _mumps_failure(self, what, err):
        """The :class:`FactorisationError` of a failed MUMPS phase, with MUMPS' own codes."""
        factor = self.ksp.getPC().getFactorMatrix()
        return FactorisationError(
            f"MUMPS could not {what} ({self.A.getSize()[0]} dofs): INFOG(1) = {factor.getMumpsInfog(1)}, "
            f"INFO(2) = {factor.getMumpsInfo(2)} (-10: numerically singular; -9: workspace"
            + (f"; PETSc error {err.ierr})" if err is not None else ")"))

    def factor_info(self):
        """The factorisation's kind, factor entries (MUMPS INFOG(9)) and flops of the elimination (RINFOG(3))."""
        factor = self.ksp.getPC().getFactorMatrix()
        entries = factor.getMumpsInfog(9)
        return dict(kind=self.ksp.getPC().getType(), entries=entries if entries >= 0 else -entries * 10 ** 6,
                    flops=factor.getMumpsRinfog(3))

    def assemble_lifting(self):
        """``-A g`` of the Dirichlet data ``g`` (independent of the right-hand side, so once per operator)."""
        with self.lifting.localForm() as loc:
            loc.set(0.0)
        fem_petsc.apply_lifting(self.lifting, [self.form], bcs=[self._constraints.bcs])
        self.lifting.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)

    def solve(self):
        """``x`` from ``b_raw``: ``b = b_raw + lifting`` with the Dirichlet values set, then back-substitution."""
        self.b.array[:] = self.b_raw.array + self.lifting.array
        fem_petsc.set_bc(self.b, self._constraints.bcs)
        return self.back_substitute()

    def back_substitute(self):
        """``x = A^{-1} b`` with the factorisation (timed, counted)."""
        t0 = time.perf_counter()
        try:
            self.ksp.solve(self.b, self.x)
        except PETSc.Error as err:
            # a failure of the solve phase itself (a failed factorisation is caught in _factorise)
            raise self._mumps_failure("solve with the step-1 factor", err) from None
        self.linear_algebra["back_substitutions"] += 1
        self.linear_algebra["back_substitution_seconds"] += time.perf_counter() - t0
        return self.x

    def reaction(self):
        """The residual ``A0 x - b_raw`` of the unconstrained equations at ``reaction_dofs`` (in their order)."""
        return self._reaction_rows @ self.x.array - self.b_raw.array[self.reaction_dofs]

    def destroy(self):
        """Free the matrices, the vectors and the factorisation (the operator is unusable after)."""
        self._reaction_rows = None
        for name in ("ksp", "A", "A0", "b", "b_raw", "x", "lifting"):
            obj = getattr(self, name, None)
            if obj is not None:
                obj.destroy()
            setattr(self, name, None)

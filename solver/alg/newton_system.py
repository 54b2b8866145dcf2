r"""The linear algebra of the Newton step solver: the step's fields at the points and the Newton matrix.

The unknowns of one Newton system are the mixed velocity-pressure dofs ``x`` of
``W`` (``N`` of them), the normal stresses ``s`` of the Coulomb parts (one per
P2 node of each part, Pa) and, when every exterior facet is constrained, one
multiplier of the zero-mean pressure.  The equations (:mod:`solver.alg.newton`):

.. math::

    F_x = K_0 x - b + \sum_q w_q\,D_q(v)^T \sigma'_q(x)
          - \sum_{\Gamma_b} M_b\,\sigma_T(x, s) = 0, \qquad
    F_s = m\,s - \mathrm{sgn}\,(F_x)_n = 0,

``K_0`` the linear part of (31) without the augmentation (inertia ``rho/dt``
and the pressure coupling), ``sigma'_q`` the stress of the proximal map at the
point ``q`` (:func:`solver.physics.proximal.dissipation_proximal`), ``M_b`` the
boundary mass of a Coulomb part (its ``slip_matrix``), ``m`` its lumped mass
and ``(F_x)_n`` the unconstrained residual at its normal dofs: the reaction of
no penetration, as the ALG's ``sigma_n``.  The Dirichlet dofs keep their
values (their rows and columns of the matrix are the identity).

:class:`PointOperators` holds, cell by cell, the deviator of ``D(u)`` and the
pressure at the three points of the degree-2 rule (those of the ALG's
``multiplier_points = "gauss"``: barycentric ``(2/3, 1/6, 1/6)`` and
permutations, weight ``A_c/3``), so that element matrices are products of
small dense arrays.  :class:`NewtonMatrix` fixes the sparsity pattern once per
mesh and writes the values of every Newton step into it; MUMPS then reuses
its symbolic analysis, and each Newton step costs one numeric LU and one
back-substitution (the matrix is not symmetric: ``d kappa/d p`` and the
threshold's ``d/d sigma_n`` are in it).
"""
from __future__ import annotations

import time

import basix
import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc
from scipy import sparse

from solver.errors import FactorisationError

#: Reference coordinates of the point of each vertex's corner: barycentric 2/3 at vertex 0, 1, 2 in turn.
_POINTS = np.array([[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]])
#: Values of a linear function at those points from its vertex values (rows: points).
_VERTEX_TO_POINTS = 0.5 * np.eye(3) + np.ones((3, 3)) / 6.0
#: Krylov iterations of one Newton direction before the Newton matrix is factorised afresh.
MAX_KRYLOV = 8


class PointOperators:
    r"""The deviator of ``D(u)`` and the pressure at the points of each cell, as arrays of element blocks.

    ``strain`` (cells, 3 points, 2, 12): the coordinates ``(a, b) = (D'_xx, D_xy)`` of the deviator at a
    point from the 12 velocity dofs of the cell (6 P2 nodes, ``(x, y)`` each), ``velocity_dofs`` (cells,
    12) their W indices; ``pressure_dofs`` (cells, 3) the W indices of the P1 pressure, whose values at the
    points are ``_VERTEX_TO_POINTS`` of them.  ``weights`` (cells, 3): ``2 A_c / 3``, the rule's weight
    times the factor of ``A:B = 2 (a a' + b b')``.  ``point_index`` (cells, 3): the DG1 node (the point's
    row in the problem's arrays at the points).
    """

    def __init__(self, problem):
        V, P = problem.V, problem.P
        mesh = problem.mesh
        v_cells = V.dofmap.list.array.reshape(-1, 6)
        V2W, P2W = problem._V2W, problem._P2W
        self.velocity_dofs = V2W[2 * v_cells[:, :, None] + np.arange(2)[None, None, :]].reshape(-1, 12)
        self.pressure_dofs = P2W[P.dofmap.list.array.reshape(-1, 3)]
        self.point_index = problem.dg1.cells
        p2 = basix.create_element(basix.ElementFamily.P, basix.CellType.triangle, 2, basix.LagrangeVariant.gll_warped)
        self._reference = p2.tabulate(1, _POINTS)[1:3, :, :, 0].transpose(1, 2, 0)   # (points, basis, d_ref)
        self._geometry = mesh.geometry.dofmap.array.reshape(-1, 3)
        self._x = mesh.geometry.x
        self.strain = self.weights = None
        self.num_points = problem.dg1.cells.size

    def update_geometry(self):
        """The element blocks on the current node positions."""
        x = self._x[self._geometry, :2]
        J = np.stack([x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]], axis=2)     # J[c, i, j] = d x_i / d X_j
        det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
        inverse = np.empty_like(J)
        inverse[:, 0, 0], inverse[:, 1, 1] = J[:, 1, 1] / det, J[:, 0, 0] / det
        inverse[:, 0, 1], inverse[:, 1, 0] = -J[:, 0, 1] / det, -J[:, 1, 0] / det
        # physical gradients grad phi_b (cells, points, basis, 2) = d_ref phi_b . J^{-1}
        grad = np.einsum("qbm,cmk->cqbk", self._reference, inverse)
        dx, dy = grad[..., 0], grad[..., 1]
        strain = np.zeros(grad.shape[:2] + (2, 6, 2))
        strain[:, :, 0, :, 0], strain[:, :, 0, :, 1] = 0.5 * dx, -0.5 * dy    # a = (u_x,x - u_y,y) / 2
        strain[:, :, 1, :, 0], strain[:, :, 1, :, 1] = 0.5 * dy, 0.5 * dx     # b = (u_x,y + u_y,x) / 2
        self.strain = strain.reshape(grad.shape[0], 3, 2, 12)
        self.weights = np.repeat((2.0 * np.abs(det) / 6.0)[:, None], 3, axis=1)

    def strain_rate(self, x):
        """``(a, b)`` of the deviator of ``D(u)`` at the points, (n, 2), from the mixed vector ``x``."""
        values = np.einsum("cqij,cj->cqi", self.strain, x[self.velocity_dofs])
        out = np.empty((self.num_points, 2))
        out[self.point_index.ravel()] = values.reshape(-1, 2)
        return out

    def pressure(self, x):
        """The pressure at the points, (n,), from the mixed vector ``x``."""
        out = np.empty(self.num_points)
        out[self.point_index.ravel()] = (x[self.pressure_dofs] @ _VERTEX_TO_POINTS.T).ravel()
        return out

    def force(self, stress, size):
        """``sum_q w_q sigma'_q : D_q(v)`` as a W vector of ``size`` from the coordinates ``(a, b)`` (n, 2)."""
        s = stress[self.point_index] * self.weights[:, :, None]                    # (cells, 3, 2)
        local = np.einsum("cqi,cqij->cj", s, self.strain)
        return np.bincount(self.velocity_dofs.ravel(), weights=local.ravel(), minlength=size)

    def tangent_blocks(self, tangent, pressure_derivative):
        """Element blocks of ``d/dx sum_q w_q sigma'_q : D_q(v)``: velocity-velocity (cells, 12, 12) from
        ``d sigma'/d D`` (n, 2, 2), and velocity-pressure (cells, 12, 3) from ``d sigma'/d p`` (n, 2)."""
        C = tangent[self.point_index] * self.weights[:, :, None, None]              # (cells, 3, 2, 2)
        S = self.strain
        vv = np.matmul(np.matmul(S.transpose(0, 1, 3, 2), C), S).sum(axis=1)
        E = pressure_derivative[self.point_index] * self.weights[:, :, None]      # (cells, 3, 2)
        vp = np.einsum("cqia,cqi,qk->cak", S, E, _VERTEX_TO_POINTS)
        return vv, vp


class NewtonMatrix:
    """The Newton matrix of one mesh on a fixed pattern, its MUMPS LU and the counts of the linear algebra.

    Args:
        problem: the :class:`~solver.alg.problem.ViscoplasticProblem` (spaces, Coulomb parts, constraints).
        points: its :class:`PointOperators`.
        physical_form: the compiled bilinear form of ``K_0`` (its sparsity is the pattern's W block).
        linear_algebra: the dict of counts and seconds its factorisations and back-substitutions add to.

    Attributes: ``size`` (unknowns), ``normal_offsets`` (the first ``s`` index of each Coulomb part),
    ``mean_row`` (the zero-mean multiplier's index, or ``None``).
    """

    def __init__(self, problem, points, physical_form, linear_algebra):
        self._problem, self._points = problem, points
        self._form = physical_form
        self._K0 = fem_petsc.create_matrix(physical_form)
        fem_petsc.assemble_matrix(self._K0, physical_form)
        self._K0.assemble()
        indptr, indices, _ = self._K0.getValuesCSR()
        N = self.num_w = len(indptr) - 1
        parts = problem.coulomb_parts
        self.normal_offsets = np.cumsum([0] + [len(part.normal_dofs) for part in parts]).astype(np.int64)
        nb = int(self.normal_offsets[-1])
        self.mean_row = None if problem.pressure_is_determined else N + nb
        self.size = N + nb + (0 if self.mean_row is None else 1)
        self._normal_dofs = np.concatenate([part.normal_dofs for part in parts]) if parts else np.zeros(0, np.int64)
        self._normal_signs = np.concatenate([np.full(len(part.normal_dofs), float(part.normal_sign))
                                             for part in parts]) if parts else np.zeros(0)
        w_rows = np.repeat(np.arange(N), np.diff(indptr))
        pattern = self._pattern(w_rows, indices.astype(np.int64))
        self.indptr, self.indices = pattern.indptr.astype(PETSc.IntType), pattern.indices.astype(PETSc.IntType)
        self._keys = np.repeat(np.arange(self.size, dtype=np.int64), np.diff(pattern.indptr)) * self.size \
            + pattern.indices
        self.nnz = len(self._keys)
        self._row_of = np.repeat(np.arange(self.size), np.diff(pattern.indptr))
        self._col_of = pattern.indices.astype(np.int64)
        # positions of the fixed contributions
        self._k0_positions = self.positions(w_rows, indices)
        self._vv_positions = self.positions(np.repeat(points.velocity_dofs, 12, axis=1).ravel(),
                                            np.tile(points.velocity_dofs, (1, 12)).ravel()).reshape(-1, 144)
        self._vp_positions = self.positions(np.repeat(points.velocity_dofs, 3, axis=1).ravel(),
                                            np.tile(points.pressure_dofs, (1, 12)).ravel()).reshape(-1, 36)
        self._friction_positions = []
        for (row, col), part, offset in zip(self._friction, parts, self.normal_offsets[:-1]):
            self._friction_positions.append((self.positions(row, part.tangent_dofs[col]),
                                             self.positions(row, N + offset + col)))
        # the s rows copy the rows of the normal dofs: source and destination positions
        source, destination = [], []
        for j, dof in enumerate(self._normal_dofs):
            lo, hi = pattern.indptr[dof], pattern.indptr[dof + 1]
            source.append(np.arange(lo, hi))
            destination.append(self.positions(np.full(hi - lo, N + j), self._col_of[lo:hi]))
        self._s_source = np.concatenate(source) if source else np.zeros(0, np.int64)
        self._s_destination = np.concatenate(destination) if destination else np.zeros(0, np.int64)
        self._s_sign = np.repeat(-self._normal_signs, [len(s) for s in source]) if source else np.zeros(0)
        self._s_diagonal = self.positions(N + np.arange(nb), N + np.arange(nb))
        if self.mean_row is not None:
            self._pressure_mass_form = fem.form(ufl.TestFunction(problem.P) * ufl.dx)
            self._mean_positions = (self.positions(np.full(len(problem._P2W), self.mean_row), problem._P2W),
                                    self.positions(problem._P2W, np.full(len(problem._P2W), self.mean_row)))
        self._k0_values = None
        self._constrained = None
        self.A = self._new_matrix()
        #: the matrix whose LU preconditions the Krylov solves: the Newton matrix of an earlier step
        self.P = self._new_matrix()
        self._factorised = False
        self.ksp = PETSc.KSP().create(problem.mesh.comm)
        self.ksp.setType("gmres")
        self.ksp.setPCSide(PETSc.PC.Side.RIGHT)
        self.ksp.setNormType(PETSc.KSP.NormType.UNPRECONDITIONED)
        self.ksp.setGMRESRestart(MAX_KRYLOV)
        self.ksp.getPC().setType("lu")
        self.ksp.getPC().setFactorSolverType("mumps")
        self.ksp.setOperators(self.A, self.P)
        self.rhs, self.solution = self.A.createVecs()
        self.linear_algebra = linear_algebra

    def _pattern(self, w_rows, w_cols):
        """The CSR pattern of the Newton matrix: K_0's, the Coulomb parts' coupling of their tangential rows to
        their normal stresses, the s rows (the rows of the normal dofs and the diagonal), the zero-mean row."""
        problem, N, parts = self._problem, self.num_w, self._problem.coulomb_parts
        rows, cols = [w_rows], [w_cols]
        self._friction = []
        for part, offset in zip(parts, self.normal_offsets[:-1]):
            Mb = part.slip_matrix[:, part.tangent_v_dofs].tocoo()
            self._friction.append((Mb.row.astype(np.int64), Mb.col.astype(np.int64)))
            rows.append(Mb.row), cols.append(part.tangent_dofs[Mb.col])
            rows.append(Mb.row), cols.append(N + offset + Mb.col)
        coupled = sparse.csr_matrix((np.ones(sum(len(r) for r in rows)), (np.concatenate(rows), np.concatenate(cols))),
                                    shape=(N, self.size))
        coupled.sum_duplicates()
        coupled.sort_indices()
        s_rows, s_cols = [], []
        for j, dof in enumerate(self._normal_dofs):
            cols_j = coupled.indices[coupled.indptr[dof]:coupled.indptr[dof + 1]]
            s_rows.append(np.full(len(cols_j) + 1, N + j)), s_cols.append(np.append(cols_j, N + j))
        if self.mean_row is not None:
            p_dofs = problem._P2W
            s_rows += [np.full(len(p_dofs), self.mean_row), p_dofs]
            s_cols += [p_dofs, np.full(len(p_dofs), self.mean_row)]
        coo = coupled.tocoo()
        all_rows = np.concatenate([coo.row] + s_rows).astype(np.int64)
        all_cols = np.concatenate([coo.col] + s_cols).astype(np.int64)
        pattern = sparse.csr_matrix((np.ones(len(all_rows)), (all_rows, all_cols)), shape=(self.size, self.size))
        pattern.sum_duplicates()
        pattern.sort_indices()
        return pattern

    def _new_matrix(self):
        A = PETSc.Mat().createAIJ(size=(self.size, self.size), csr=(self.indptr, self.indices, np.zeros(self.nnz)))
        A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
        return A

    def positions(self, rows, cols):
        """The positions in the CSR data of the entries ``(rows, cols)`` (each in the pattern)."""
        keys = np.asarray(rows, dtype=np.int64) * self.size + np.asarray(cols, dtype=np.int64)
        found = np.searchsorted(self._keys, keys)
        assert np.all(self._keys[np.minimum(found, self.nnz - 1)] == keys), "entry outside the Newton pattern"
        return found

    def update_geometry(self):
        """Assemble K_0 (inertia and pressure coupling) on the current geometry and dt."""
        self._K0.zeroEntries()
        fem_petsc.assemble_matrix(self._K0, self._form)
        self._K0.assemble()
        indptr, indices, self._k0_values = self._K0.getValuesCSR()
        #: K_0 as a scipy CSR matrix (W x W), for the residuals
        self.k0 = sparse.csr_matrix((self._k0_values, indices, indptr), shape=(self.num_w,) * 2)
        #: the lumped P1 mass int q_i dx at the pressure dofs (m^2): the weights of the zero mean, if imposed
        self.pressure_mass = None if self.mean_row is None else fem.assemble_vector(self._pressure_mass_form).array.copy()
        self._friction_values = []
        for (row, col), part in zip(self._friction, self._problem.coulomb_parts):
            Mb = part.slip_matrix[:, part.tangent_v_dofs].tocsr()
            self._friction_values.append(np.asarray(Mb[row, col]).ravel())

    def set_constraints(self, constrained):
        """The Dirichlet dofs (W indices) whose rows and columns are the identity."""
        mask = np.zeros(self.size, dtype=bool)
        mask[np.asarray(constrained, dtype=np.int64)] = True
        self._constrained = mask
        self._zeroed = np.nonzero(mask[self._row_of] | mask[self._col_of])[0]
        self._unit = self.positions(np.nonzero(mask)[0], np.nonzero(mask)[0])

    def assemble(self, vv, vp, friction):
        """Write the Newton matrix: ``vv``, ``vp`` the dissipation's element blocks
        (:meth:`PointOperators.tangent_blocks`), ``friction`` per Coulomb part ``(d sigma_T/d u_T,
        d sigma_T/d s)`` at its nodes."""
        data = np.zeros(self.nnz)
        data[self._k0_positions] += self._k0_values
        data += np.bincount(self._vv_positions.ravel(), weights=vv.ravel(), minlength=self.nnz)
        data += np.bincount(self._vp_positions.ravel(), weights=vp.ravel(), minlength=self.nnz)
        for (row, col), (tt, ts), values, (du, ds) in zip(self._friction, self._friction_positions,
                                                         self._friction_values, friction):
            # F_x -= M_b sigma_T(u_T, s)
            data += np.bincount(tt, weights=-values * du[col], minlength=self.nnz)
            data += np.bincount(ts, weights=-values * ds[col], minlength=self.nnz)
        data[self._s_destination] = self._s_sign * data[self._s_source]
        data[self._s_diagonal] += np.concatenate([part.lumped_mass for part in self._problem.coulomb_parts]) \
            if self._problem.coulomb_parts else 0.0
        if self.mean_row is not None:
            mass = self.pressure_mass
            data[self._mean_positions[0]] = mass
            data[self._mean_positions[1]] = mass
        data[self._zeroed] = 0.0
        data[self._unit] = 1.0
        self._data = data
        self.A.setValuesCSR(self.indptr, self.indices, data)
        self.A.assemble()

    def _factorise(self):
        """The LU of the current Newton matrix becomes the preconditioner (timed, counted)."""
        t0 = time.perf_counter()
        self.P.setValuesCSR(self.indptr, self.indices, self._data)
        self.P.assemble()
        self.ksp.setOperators(self.A, self.P)
        try:
            self.ksp.setUp()
        except PETSc.Error as err:
            raise FactorisationError(f"MUMPS could not factorise the Newton matrix ({self.size} unknowns): "
                                     f"PETSc error {err.ierr}") from None
        factor = self.ksp.getPC().getFactorMatrix()
        if factor.getMumpsInfog(1) < 0:
            raise FactorisationError(f"MUMPS could not factorise the Newton matrix ({self.size} unknowns): "
                                     f"INFOG(1) = {factor.getMumpsInfog(1)}, INFO(2) = {factor.getMumpsInfo(2)}")
        self._factorised = True
        self.linear_algebra["factorisations"] += 1
        self.linear_algebra["factorisation_seconds"] += time.perf_counter() - t0


    def solve(self, rhs, rtol, reuse):
        """The Newton direction for ``rhs`` (an array): GMRES on the current matrix to the relative
        residual ``rtol``, preconditioned by the LU of the current matrix, or with ``reuse`` of the last
        one factorised; where that needs more than :data:`MAX_KRYLOV` iterations the current matrix is
        factorised and the solve repeated.  Each iteration is one back-substitution (timed, counted with
        the factorisations)."""
        if not (reuse and self._factorised):
            self._factorise()
        self.rhs.array[:] = rhs
        for attempt in range(2):
            t0 = time.perf_counter()
            self.ksp.setTolerances(rtol=rtol, atol=0.0, max_it=MAX_KRYLOV)
            self.solution.set(0.0)
            self.ksp.solve(self.rhs, self.solution)
            # right preconditioning: one back-substitution an iteration and one for the solution
            self.linear_algebra["back_substitutions"] += self.ksp.getIterationNumber() + 1
            self.linear_algebra["back_substitution_seconds"] += time.perf_counter() - t0
            if self.ksp.getConvergedReason() > 0 or attempt == 1:
                break
            self._factorise()
        self.krylov_iterations = self.ksp.getIterationNumber()
        return self.solution.array.copy()

    def destroy(self):
        for name in ("ksp", "A", "P", "rhs", "solution", "_K0"):
            obj = getattr(self, name, None)
            if obj is not None:
                obj.destroy()
            setattr(self, name, None)

r"""The UFL forms of the ALG: helpers, the forms of step 1, and the step-1 fields at the DG1 nodes.

:class:`Step1Forms` compiles the forms of (31)-(32) once per problem; the
iteration re-assembles only the part of the right-hand side fixed during a
solve and applies the multiplier terms as matrices (:class:`TransferMatrix`).

The stress deviator ``sigma'`` and the strain-rate multiplier ``gamma`` are
discontinuous P1 fields stored as 3-vectors ``(xx, yy, xy)``; the local
step (33) works node by node on them, so it needs ``D(u)`` and ``p`` of the
step-1 solution at the same DG1 nodes.  :class:`DG1Projection` evaluates both
exactly with fixed sparse matrices instead of an interpolation per iteration.
"""
from __future__ import annotations

import basix
import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc
from scipy import sparse

from solver.alg.settings import MULTIPLIER_POINTS  # noqa: F401  (the choices of DG1Projection)
from solver.mesh import geometry
from solver.physics import constitutive as law


def tensor_from_components(c):
    """UFL 2x2 symmetric tensor from a 3-vector ``(xx, yy, xy)``."""
    return ufl.as_matrix([[c[0], c[2]], [c[2], c[1]]])


def strain_rate(u):
    """``D(u) = (grad u + grad u^T)/2`` (Section 2.1)."""
    return ufl.sym(ufl.grad(u))


def deviatoric_strain_rate(u):
    """In-plane deviator ``D(u) - tr(D(u))/2 I``.

    The discrete velocity is divergence free only weakly, so ``D(u)`` has
    a small trace; ``sigma'`` and ``gamma`` are kept deviatoric (the
    trace of ``sigma'`` would otherwise mix with the pressure, which sets
    the yield limit kappa(p)).
    """
    D = strain_rate(u)
    return D - 0.5 * ufl.tr(D) * ufl.Identity(2)


def strain_rate_components(u):
    """The deviator of ``D(u)`` as the 3-vector ``(xx, yy, xy)`` of the DG1 fields."""
    D = deviatoric_strain_rate(u)
    return ufl.as_vector([D[0, 0], D[1, 1], D[0, 1]])


class Step1Forms:
    r"""The forms of step 1 (31)-(32), compiled once, and the vector of the right-hand side fixed during a solve.

    .. math::

        a((u, p), (v, q)) = \int \rho/\Delta t\, u\cdot v + r D'(u):D(v) - p\,\mathrm{div}\,v
            - q\,\mathrm{div}\,u \,dx + \sum_{\Gamma_b} \int r_f u_T v_T \,ds

        L_{fixed}(v) = \int \rho/\Delta t\, u^{k-1}\cdot v + \rho f\cdot v \,dx + \int t\cdot v\,ds_N

        L(v) = L_{fixed}(v) - \int (\sigma' - r\gamma):D(v)\,dx
            + \sum_{\Gamma_b} \int (r_f\delta + \sigma_T) v_T\,ds

    (``D'`` the deviator, ``1/Delta t = 0`` for the steady problem).

    Args:
        W: the mixed P2-P1 space.
        density, gravity, body_force: rho (kg/m^3), f (m/s^2, 2 numbers), an
            optional extra body force (N/m^3, UFL expression or ``None``).
        dt: the time step (s) or ``None``; changed by :meth:`set_time_step`.
        r: the augmentation parameter (Pa s): a number or a DG1 function
            (:class:`~solver.alg.augmentation.Augmentation`).
        u_old, sigma_dev, gamma: the functions ``u^{k-1}``, sigma', gamma.
        tractions: ``{tag: t}``, t two numbers (Pa) or a UFL vector expression.
        coulomb_parts: the :class:`~solver.alg.coulomb.CoulombBoundary` parts (their terms, in order).
        ds: the exterior facet measure with the facet tags.

    Attributes:
        bilinear, rhs, fixed_rhs: the compiled ``a``, ``L`` and ``L_fixed``.
        b_fixed: the assembled ``L_fixed`` (:meth:`assemble_fixed_rhs`).
    """

    def __init__(self, W, *, density, gravity, body_force, dt, r, u_old, sigma_dev, gamma, tractions,
                 coulomb_parts, ds):
        mesh = W.mesh
        # rho / dt and rho f are one Constant each, not products of two: UFL orders the operands of a
        # product of two Constants by their creation counts as text ("100" < "99"), so the same form
        # compiled at another point of a run (a resumed run) had another kernel and differed at round-off
        self._density = float(density)
        self._mass_rate = fem.Constant(mesh, PETSc.ScalarType(0.0 if dt is None else self._density / dt))
        if not isinstance(r, fem.Function):
            r = fem.Constant(mesh, PETSc.ScalarType(r))
        (u, p), (v, q) = ufl.TrialFunctions(W), ufl.TestFunctions(W)
        weight = fem.Constant(mesh, PETSc.ScalarType(tuple(self._density * np.asarray(gravity, float))))
        Dv = strain_rate(v)
        a = (self._mass_rate * ufl.inner(u, v) + r * ufl.inner(deviatoric_strain_rate(u), Dv)
             - p * ufl.div(v) - q * ufl.div(u)) * ufl.dx
        force = weight if body_force is None else weight + body_force
        L_fixed = (self._mass_rate * ufl.inner(u_old, v) + ufl.inner(force, v)) * ufl.dx
        for tag, value in tractions.items():
            if not isinstance(value, ufl.core.expr.Expr):
                value = fem.Constant(mesh, PETSc.ScalarType(tuple(np.asarray(value, float))))
            L_fixed += ufl.inner(value, v) * ds(tag)
        # the whole right-hand side as written in (31); the iteration applies
        # its multiplier terms as matrices (DG1Projection.stress_matrix and
        # CoulombBoundary.slip_matrix), and tests check both give the same vector
        L = L_fixed - ufl.inner(tensor_from_components(sigma_dev) - r * tensor_from_components(gamma), Dv) * ufl.dx
        for part in coulomb_parts:
            a_part, L_part = part.step1_terms(u, v)
            a += a_part
            L += L_part
        self.bilinear, self.rhs, self.fixed_rhs = fem.form(a), fem.form(L), fem.form(L_fixed)
        self.b_fixed = fem_petsc.create_vector(self.fixed_rhs)

    def set_time_step(self, dt):
        self._mass_rate.value = 0.0 if dt is None else self._density / dt

    @property
    def mass_rate(self):
        """The Constant ``rho / dt`` (0 for the steady problem) of the forms, changed by :meth:`set_time_step`."""
        return self._mass_rate

    def assemble_fixed_rhs(self):
        """``b_fixed``: the terms that stay fixed during one solve (``u^{k-1}``, weight, tractions)."""
        with self.b_fixed.localForm() as loc:
            loc.set(0.0)
        fem_petsc.assemble_vector(self.b_fixed, self.fixed_rhs)

    def assembled_rhs(self):
        """The right-hand side ``L`` assembled from its UFL form, as an array (reference for the matrix version)."""
        b = fem_petsc.create_vector(self.rhs)
        fem_petsc.assemble_vector(b, self.rhs)
        out = b.array.copy()
        b.destroy()
        return out

    def destroy(self):
        if self.b_fixed is not None:
            self.b_fixed.destroy()
            self.b_fixed = None


def velocity_mass_diagonal(V):
    """The diagonal of the P2 mass matrix ``int phi_i phi_i dx`` (m^2) at the nodes of ``V`` (one per node).

    Exact per triangle: ``A/30`` at a vertex, ``8A/45`` at an edge midpoint
    (the row sums of the P2 mass vanish at the vertices, so the lumped mass
    is no mass).  The residual forces of :mod:`solver.alg.residuals` are
    divided by ``rho`` times it.
    """
    mesh = V.mesh
    cells = V.dofmap.list.array.reshape(-1, 6)
    area = np.abs(geometry.signed_areas(mesh))
    local = np.array([1 / 30, 1 / 30, 1 / 30, 8 / 45, 8 / 45, 8 / 45])
    return np.bincount(cells.ravel(), weights=(area[:, None] * local).ravel(), minlength=V.dofmap.index_map.size_local)


class TransferMatrix:
    """A bilinear form compiled once, assembled into one reused PETSc matrix, read as a scipy CSR matrix.

    The multiplier terms of (31) are applied as sparse matrix products in
    the iteration; their matrices depend on the node positions only, so they
    are re-assembled at each geometry update (:meth:`assemble`), never
    recompiled.
    """

    def __init__(self, bilinear_form):
        self.form = fem.form(bilinear_form)
        self._petsc = None
        self.matrix = None

    def assemble(self):
        """Assemble on the current geometry; return (and keep as ``matrix``) the scipy CSR matrix."""
        if self._petsc is None:
            self._petsc = fem_petsc.create_matrix(self.form)
        A = self._petsc
        A.zeroEntries()
        fem_petsc.assemble_matrix(A, self.form)
        A.assemble()
        indptr, indices, data = A.getValuesCSR()
        self.matrix = sparse.csr_matrix((data, indices, indptr), shape=A.getSize())
        # the pattern of a mixed-space form holds every dof of the cell: drop its exact zeros (the pressure
        # columns of a velocity-only term), which the products of every iteration would otherwise visit
        self.matrix.eliminate_zeros()
        return self.matrix

    def destroy(self):
        if self._petsc is not None:
            self._petsc.destroy()
            self._petsc = None


class StressMatrix:
    r"""The stress matrix ``S: tau -> -int T(tau):D(v) dx`` (W rows, DG1 tensor columns) built cell by cell in numpy.

    ``T(tau) = [[tau_xx, tau_xy], [tau_xy, tau_yy]]`` for the DG1 3-vector ``tau``
    and ``v`` the P2 velocity of the mixed space.  On an affine triangle the
    integrand is a product of linear functions, so every entry is
    ``-|det J| sum_m (J^{-1})_{mk} M_{abm}`` with the reference integrals
    ``M_{abm} = int psi_a d_m phi_b`` of the DG1 basis ``psi_a`` and the
    derivatives of the P2 basis ``phi_b`` (degree-2 Gauss rule, exact), ``k``
    the derivative that component ``c`` of ``tau`` and ``d`` of ``v`` pair:
    ``xx`` with ``d_x v_x``, ``yy`` with ``d_y v_y``, ``xy`` with ``d_y v_x`` and
    ``d_x v_y`` (``T:D`` counts it twice).  A DG1 column belongs to one cell,
    so every entry is one cell's term: the pattern is fixed by the topology and
    an update of the geometry computes the values only, for ``S``, its
    transpose and ``S (L (x) I_3)`` for a per-cell 3x3 map ``L`` of the DG1
    nodes, each into a fixed CSR pattern (``S`` and its map share one).  A test compares them with DOLFINx's
    assembly of the form to round-off; on the mesh of the eta = 1 collapse at
    t = 0.1 s (2 950 cells) the DG1 geometry update takes 5.7-6.4 ms instead
    of 14.7-16.3 ms with that assembly and scipy's product and transpose.

    Args:
        W: the mixed P2-P1 space; V, V2W: its collapsed velocity space and the W index of each V dof.
        Q: the DG1 tensor space (3 components per node).
        node_map: ``L`` (3x3, vertex values from the values at the points), or ``None``.
    """

    #: (component of tau, component of v, derivative) of the entries that are not zero
    PAIRS = ((0, 0, 0), (1, 1, 1), (2, 0, 1), (2, 1, 0))

    def __init__(self, W, V, V2W, Q, node_map=None):
        mesh = W.mesh
        points, weights = basix.make_quadrature(basix.CellType.triangle, 2)
        p2 = basix.create_element(basix.ElementFamily.P, basix.CellType.triangle, 2, basix.LagrangeVariant.gll_warped)
        p1 = basix.create_element(basix.ElementFamily.P, basix.CellType.triangle, 1, basix.LagrangeVariant.gll_warped)
        derivatives = p2.tabulate(1, points)[1:3, :, :, 0]          # (m, q, b)
        values = p1.tabulate(0, points)[0, :, :, 0]                  # (q, a)
        self._reference = np.einsum("q,qa,mqb->abm", weights, values, derivatives)
        self._node_map = None if node_map is None else np.asarray(node_map, dtype=float)
        self._geometry = mesh.geometry.dofmap.array.reshape(-1, 3)
        self._x = mesh.geometry.x
        v_cells = V.dofmap.list.array.reshape(-1, 6)
        q_cells = Q.dofmap.list.array.reshape(-1, 3)
        V2W = np.asarray(V2W)
        # rows and columns of the entries in the order (cell, pair, a, b)
        c, d, _ = np.array(self.PAIRS).T
        rows = V2W[2 * v_cells[:, None, None, :] + d[None, :, None, None]]
        cols = 3 * q_cells[:, None, :, None] + c[None, :, None, None]
        rows, cols = np.broadcast_arrays(rows, cols)
        shape = (W.dofmap.index_map.size_local * W.dofmap.index_map_bs, 3 * Q.dofmap.index_map.size_local)
        self._S = self._pattern(rows.ravel(), cols.ravel(), shape)
        self._ST = self._pattern(cols.ravel(), rows.ravel(), shape[::-1])

    @staticmethod
    def _pattern(rows, cols, shape):
        """A CSR matrix of the entries (each position once) and the entry order of its data."""
        order = np.arange(1, len(rows) + 1, dtype=float)
        matrix = sparse.csr_matrix((order, (rows, cols)), shape=shape)
        matrix.has_sorted_indices = True
        return matrix, matrix.data.astype(np.int64) - 1

    def _entries(self):
        """The entries (cell, pair, a, b) on the current geometry."""
        x = self._x[self._geometry, :2]                              # (cells, 3 vertices, 2)
        J = np.stack([x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]], axis=2)  # columns: the edges from vertex 0
        det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
        inverse = np.empty_like(J)
        inverse[:, 0, 0], inverse[:, 1, 1] = J[:, 1, 1] / det, J[:, 0, 0] / det
        inverse[:, 0, 1], inverse[:, 1, 0] = -J[:, 0, 1] / det, -J[:, 1, 0] / det
        # grad phi_b . e_k = sum_m (J^{-1})_{mk} d_m phi_b, for the derivative k of each pair
        k = np.array([pair[2] for pair in self.PAIRS])
        rows = inverse[:, :, k].transpose(0, 2, 1).reshape(-1, 2)   # (cells * pairs, m)
        E = (rows @ self._reference.reshape(-1, 2).T).reshape(len(J), len(k), 3, 6)
        return E * -np.abs(det)[:, None, None, None]                 # (cells, pair, a, b)

    def matrices(self):
        """``(S^T, S (L (x) I_3))`` on the current geometry (``S`` itself in place of the second without a node
        map); the index arrays of the fixed patterns are shared, only the values are new."""
        E = self._entries()
        ST, order_T = self._ST
        S, order = self._S
        transpose = sparse.csr_matrix((E.ravel()[order_T], ST.indices, ST.indptr), shape=ST.shape)
        # (S L)[row, node j] = sum_i S[row, node i] L[i, j] over the cell's three nodes
        mapped = E if self._node_map is None else np.matmul(self._node_map.T, E)
        return transpose, sparse.csr_matrix((mapped.ravel()[order], S.indices, S.indptr), shape=S.shape)


#: Values of a linear function at the points ``(2/3, 1/6, 1/6)`` (and permutations) from its vertex values.
_VERTEX_TO_GAUSS = 0.5 * np.eye(3) + np.ones((3, 3)) / 6.0
#: Its inverse: vertex values from the values at the three points.
_GAUSS_TO_VERTEX = 2.0 * np.eye(3) - np.ones((3, 3)) / 3.0


class DG1Projection:
    r"""The step-1 fields where the local step (33) acts, the quadrature of its norms, and the stress matrix.

    ``sigma'`` and ``gamma`` are DG1 (linear on each triangle).  The local
    step (33) is node-wise, so the iteration needs ``D(u)`` and ``p`` of the
    step-1 solution at the same points as the multipliers.  Two choices
    (``points``):

    - ``"gauss"`` (default): the multipliers are held by their values at the
      three points of the symmetric degree-2 rule, barycentric
      ``(2/3, 1/6, 1/6)`` and permutations, weights ``A_c/3``.  The rule is
      exact for the products of two linear fields in (31), so step 1 (the
      paper's forms, integrated exactly) and the pointwise step 2 minimise one
      discrete augmented Lagrangian in the inner product ``sum_q w_q a_q:b_q``:
      the iteration is an exact ADMM, and the discrete problem is the
      minimisation of the inertia and work plus the dissipation integrated by
      that rule.  Every point is interior, so the yield limit
      ``kappa0 + mu_s p`` at a point of a cell on the free surface is that of
      the pressure inside the cell, and a lithostatic rest state (``sigma'``
      and ``p`` linear, ``||sigma'|| <= mu_s p`` pointwise) is a discrete
      solution, held at rest by the iteration.
    - ``"vertices"`` (the paper's, Appendix 7.2): the values at the vertices
      (the DG1 dofs).  Step 1 integrates exactly, step 2 is the proximal map
      of the vertex-lumped dissipation: two different Lagrangians, and at a
      free-surface vertex the yield limit is ``mu_s [p]_+`` of a pressure
      0 +- its iteration error (measured: a layer at rest creeps, 5-70 mm/s).

    ``D(u)`` of a P2 velocity is linear on each (affine) triangle, so its
    DG1 interpolation is its L2 projection ``M^{-1} B u``; the DG1 mass
    matrix is block diagonal, ``M_c^{-1} = (3 / A_c) (4 I - J)`` per cell.
    ``B`` (the deviator of ``D(u)`` tested with DG1) is the transpose of
    the stress matrix ``S`` (``-int T(tau):D(v)``, the multiplier term
    ``-(sigma' - r gamma):D(v)`` of (31) as a matrix) recombined node by
    node: rows ``(xx, yy, xy)`` of ``B`` are ``(-S_xx + S_yy, -S_yy + S_xx, -S_xy) / 2``
    of ``S^T`` (the ``xy`` column of ``S`` carries the factor 2 of ``T:D``).
    So

    .. math::

        D(u)_{\text{vertices}} = A_c^{-1} \, U \, S^T x,

    with the unit-area projection ``U = 3 (4 I - J) R`` (``R`` the node-wise
    recombination) fixed by the topology and the inverse cell areas
    ``A_c^{-1}`` by the geometry; at the Gauss points ``G D_vertices`` with
    ``G = I/2 + J/6`` per cell (``G^{-1} = 2 I - J/3``).  The P1 pressure at
    the vertices is an injection.

    Args:
        W: the mixed P2-P1 space of step 1.
        P: the collapsed P1 pressure space.
        Q: the DG1 tensor space ``(xx, yy, xy)``.
        Qs: the DG1 scalar space (same dof numbering as ``Q``, one dof per node).
        points: :data:`MULTIPLIER_POINTS`.
        velocity: ``(V, V2W)``, the collapsed P2 velocity space and the W index of each of its dofs.

    Arrays "at the points" have one row per DG1 dof (the point of that dof's
    vertex's corner of the cell).  Call :meth:`update_geometry` before use
    and after every mesh motion.
    """

    def __init__(self, W, P, Q, Qs, points, velocity):
        self._mesh = W.mesh
        self._stress = StressMatrix(W, *velocity, Q, _GAUSS_TO_VERTEX if points == "gauss" else None)
        self._mass_form = fem.form(ufl.TestFunction(Qs) * ufl.dx)
        self.points = points
        cells = Qs.dofmap.list.array.reshape(-1, 3)
        #: the DG1 node indices of each cell (m, 3)
        self.cells = cells
        p_cells = P.dofmap.list.array.reshape(-1, 3)
        self.pressure_to_dg = np.empty(cells.size, dtype=np.int64)
        self.pressure_to_dg[cells.ravel()] = p_cells.ravel()
        n = Qs.dofmap.index_map.size_local
        # the per-cell maps between vertex values and values at the points (identities for "vertices")
        to_points = _VERTEX_TO_GAUSS if points == "gauss" else np.eye(3)
        to_vertices = _GAUSS_TO_VERTEX if points == "gauss" else np.eye(3)
        self._to_points = _cellwise(cells, to_points, n)
        self._to_vertices = _cellwise(cells, to_vertices, n)
        # (A_c M_c^{-1}) per cell, times the node-wise recombination: fixed by the topology
        inverse_mass = sparse.kron(_cellwise(cells, 3.0 * (4.0 * np.eye(3) - 1.0), n), sparse.identity(3)).tocsr()
        recombine = sparse.kron(sparse.identity(n),
                                np.array([[-0.5, 0.5, 0.0], [0.5, -0.5, 0.0], [0.0, 0.0, -0.5]]))
        self._to_points_tensor = sparse.kron(self._to_points, sparse.identity(3)).tocsr()
        self._unit_projection = (self._to_points_tensor @ inverse_mass @ recombine).tocsr()
        self._to_vertices_tensor = sparse.kron(self._to_vertices, sparse.identity(3)).tocsr()
        #: the cell of each DG1 node (n,)
        self.cell_of_node = np.empty(n, dtype=np.int64)
        self.cell_of_node[cells.ravel()] = np.repeat(np.arange(len(cells)), 3)
        self.weights = self.stress_matrix = self._stress_matrix_T = self._inverse_area = None
        self.node_heights = self.cell_heights = None

    def update_geometry(self):
        """Re-assemble what depends on the node positions: ``weights``, ``S``, ``S^T``, areas and heights."""
        #: A_c/3 per point: the weights of the rule (and of the lumped vertex quadrature) for nodal L2 norms
        self.weights = fem.assemble_vector(self._mass_form).array.copy()
        #: the stress matrix on arrays at the points: tau -> -int T(tau):D(v) dx, W rows
        self._stress_matrix_T, self.stress_matrix = self._stress.matrices()
        area = np.abs(geometry.signed_areas(self._mesh))
        self._inverse_area = np.repeat(1.0 / area[self.cell_of_node], 3)
        #: the smallest altitude of each cell, and of each point's cell (m)
        self.cell_heights = geometry.smallest_heights(self._mesh)
        self.node_heights = self.cell_heights[self.cell_of_node]

    def strain_rate(self, x):
        """The deviator of ``D(u)`` at the points (n, 3 flattened) from the mixed solution vector ``x`` (exact)."""
        # the inverse area is constant on a cell, so it commutes with the cell-wise map to the points
        return self._inverse_area * (self._unit_projection @ (self._stress_matrix_T @ x))

    def pressure(self, p):
        """The P1 pressure (dof values ``p``) at the points."""
        return self._to_points @ p[self.pressure_to_dg]

    def vertex_values(self, A):
        """The DG1 vertex values (the dofs) of arrays ``A`` at the points, (n,) or (n, 3)."""
        A = np.asarray(A)
        if A.ndim == 1:
            return self._to_vertices @ A
        return (self._to_vertices_tensor @ A.ravel()).reshape(A.shape)

    def point_values(self, A):
        """The values at the points of DG1 arrays ``A`` of vertex values, (n,) or (n, 3)."""
        A = np.asarray(A)
        if A.ndim == 1:
            return self._to_points @ A
        return (self._to_points_tensor @ A.ravel()).reshape(A.shape)

    def l2_norm(self, A):
        """L2 norm over the domain of ``||A||`` for tensors ``A`` (n, 3) at the points (the rule's weights)."""
        return float(np.sqrt(self.weights @ law.tensor_norm_squared(A)))

    def destroy(self):
        """Nothing to free: the matrices are scipy's (kept for the owners that destroy every part)."""


def _cellwise(cells, local, n):
    """The (n x n) sparse matrix of the same 3x3 ``local`` map on the DG1 nodes of each cell."""
    rows = np.repeat(cells[:, :, None], 3, axis=2).ravel()
    cols = np.repeat(cells[:, None, :], 3, axis=1).ravel()
    values = np.broadcast_to(local, (len(cells), 3, 3)).ravel()
    return sparse.csr_matrix((values, (rows, cols)), shape=(n, n))

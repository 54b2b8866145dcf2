r"""The decomposition-coordination / augmented Lagrangian iteration (ALG), Appendix 7.

One nonlinear problem -- steady (no inertia) or one backward-Euler step
(26)-(30) -- on a fixed DOLFINx mesh, solved by the three steps of
Appendix 7.2 at every iteration ``n``:

Step 1, eqs. (31)-(32): a linear Stokes-type problem for ``(u, p)``

.. math::

    \int \rho\frac{u - u^{k-1}}{\Delta t}\cdot v + r D(u):D(v) - p\,\mathrm{div}\,v
        - q\,\mathrm{div}\,u \,dx + \sum_{\Gamma_b} \int r_f u_T v_T \,ds
    = \int \rho f\cdot v - (\sigma' - r\gamma):D(v)\,dx
        + \sum_{\Gamma_b} \int (r_f\delta + \sigma_T) v_T\,ds + \int t\cdot v\,ds_N

Step 2, eqs. (33)-(34): node-wise proximal maps for the strain-rate multiplier
``gamma`` (DG1 nodes) and the slip multiplier ``delta`` (P2 boundary nodes),
with ``eta(||D(u)||, p)`` and ``kappa(p)`` updated from the step-1 fields.

Step 3: multiplier updates ``sigma' += r (D(u) - gamma)`` and
``sigma_T -= r_f (u_T - delta)``.

The material-derivative term ``u . grad u`` of (26) is absent: the time
stepper moves the mesh with the material (Lagrangian/ALE frame), so the
step-1 operator depends only on the mesh, ``dt``, ``r`` and ``r_f`` and is
assembled and factorised (MUMPS LU) once, then reused by every iteration;
only the right-hand side is re-assembled.

Spaces (Appendix 7.2): velocity continuous P2, pressure continuous P1,
``sigma'`` and ``gamma`` discontinuous P1 stored as ``(xx, yy, xy)``,
``sigma_T`` and ``delta`` on the P2 nodes of each Coulomb boundary part
(one tangential component per node in 2-D).

The normal stress ``sigma_n`` of the friction law is the reaction of the
no-penetration constraint: the residual of the unconstrained step-1
equations at the constrained normal velocity dofs, divided by the lumped
boundary mass of each node.  At convergence it is the normal component of
``sigma n`` in the sense of the weak form (on a resting column it equals
minus the weight of the column above the node per unit area).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Dict, NamedTuple, Optional

import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc
from scipy import sparse

from solver.physics import boundary as bc_kinds
from solver.physics import constitutive as law
from solver.mesh import geometry
from solver.alg.acceleration import AndersonAcceleration
from solver.alg.settings import CRITERIA, AlgorithmSettings, SolveResult
from solver.errors import ConvergenceError, ParameterError, require, require_positive
from solver.physics.rheology import Rheology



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
    D = deviatoric_strain_rate(u)
    return ufl.as_vector([D[0, 0], D[1, 1], D[0, 1]])


class CoulombState(NamedTuple):
    """State of one Coulomb part at its P2 nodes (see :meth:`ViscoplasticProblem.coulomb_state`)."""

    normal_axis: int
    xy: np.ndarray
    sigma_n: np.ndarray
    sigma_T: np.ndarray
    delta: np.ndarray
    u_T: np.ndarray


@dataclass
class _CoulombPart:
    """Per-node data of one Coulomb boundary part (serial numbering)."""

    tag: int
    mu: float
    eta_f: float
    r_f: float
    normal_axis: int
    normal_sign: int
    nodes: np.ndarray          # P2 node indices in V
    normal_dofs: np.ndarray    # W dofs of the normal velocity component
    tangent_dofs: np.ndarray   # W dofs of the tangential component
    tangent_v_dofs: np.ndarray  # V dofs of the tangential component
    lumped_mass: np.ndarray    # int_part phi_i ds, m
    rhs_function: fem.Function  # r_f delta + sigma_T as a V function
    sigma_T: np.ndarray = field(default=None)
    delta: np.ndarray = field(default=None)
    sigma_n: np.ndarray = field(default=None)
    slip_matrix: object = None  # (W x V) scipy matrix of int w_t v_t ds over the part


#: The functions that carry a problem's state from one solve to the next.
_STATE_FUNCTIONS = ("w", "u", "p", "u_old", "sigma_dev", "gamma", "_D_nodes", "_p_nodes")


class ViscoplasticProblem:
    """A viscoplastic (Drucker–Prager, constant-eta or mu(I)) flow problem on a DOLFINx mesh.

    Args:
        mesh: a 2-D ``dolfinx.mesh.Mesh`` (serial).
        facet_tags: ``dolfinx.mesh.MeshTags`` of the boundary facets.
        rheology: :class:`solver.rheology.Rheology`.
        boundary_conditions: ``{tag: condition}`` with conditions from
            :mod:`solver.boundary`; untagged exterior facets are stress free.
        density: rho in kg/m^3.
        gravity: body acceleration f in m/s^2 (2 numbers), e.g.
            ``gravity_vector(theta)``; the body force is ``rho f``.
        body_force: optional extra body force in N/m^3 (UFL expression).
        dt: time step in s for one backward-Euler step (26) with inertia
            ``rho (u - u_old)/dt``; ``None`` for the steady problem.
        settings: :class:`AlgorithmSettings`.

    The state (``u``, ``p``, ``sigma'``, ``gamma``, ``sigma_T``, ``delta``)
    persists between calls of :meth:`solve`, so each solve warm-starts from
    the previous one.
    """

    def __init__(self, mesh, facet_tags, rheology: Rheology, boundary_conditions, *,
                 density=1550.0, gravity=(0.0, -9.81), body_force=None, dt=None,
                 settings: Optional[AlgorithmSettings] = None):
        require(mesh.comm.size == 1, "MPI size", mesh.comm.size, "the solver runs in serial")
        require(mesh.topology.dim == 2, "mesh dimension", mesh.topology.dim, "must be 2")
        require(isinstance(rheology, Rheology), "rheology", rheology, "must be a solver.Rheology")
        require_positive("density", density)
        gravity = np.asarray(gravity, dtype=float)
        require(gravity.shape == (2,) and np.all(np.isfinite(gravity)), "gravity", gravity,
                "must be two finite numbers (m/s^2)")
        if dt is not None:
            require_positive("dt", dt)
        self.mesh, self.facet_tags, self.rheology = mesh, facet_tags, rheology
        self.density = float(density)
        self.gravity = gravity
        self.settings = settings or AlgorithmSettings()
        self._check_conditions(boundary_conditions)
        self.boundary_conditions = dict(boundary_conditions)

        cell = mesh.ufl_cell()
        self.W = fem.FunctionSpace(mesh, ufl.MixedElement(
            [ufl.VectorElement("Lagrange", cell, 2), ufl.FiniteElement("Lagrange", cell, 1)]))
        self.V, V2W = self.W.sub(0).collapse()
        self.P, P2W = self.W.sub(1).collapse()
        self._V2W, self._P2W = np.asarray(V2W), np.asarray(P2W)
        self.Q = fem.VectorFunctionSpace(mesh, ("DG", 1), dim=3)
        self.Qs = fem.FunctionSpace(mesh, ("DG", 1))
        # node-wise local steps pair the tensor and scalar DG1 arrays row by row
        assert np.array_equal(self.Q.dofmap.list.array, self.Qs.dofmap.list.array)

        self.w = fem.Function(self.W)
        self.u = fem.Function(self.V, name="velocity")
        self.p = fem.Function(self.P, name="pressure")
        self.u_old = fem.Function(self.V, name="previous_velocity")
        self.sigma_dev = fem.Function(self.Q, name="stress_deviator")
        self.gamma = fem.Function(self.Q, name="strain_rate_multiplier")
        self._D_nodes = fem.Function(self.Q)
        self._p_relaxed = None
        self._transfer_petsc = {}       # PETSc matrices of the transfer forms, reused at each geometry update
        self._solved_multipliers = []   # multipliers after the last two solves (warm_start)
        self._facet_override = {}
        self._p_nodes = fem.Function(self.Qs)

        L = np.sqrt(self._area())
        g = float(np.linalg.norm(gravity))
        s = self.settings
        self.r = s.r if s.r is not None else rheology.reference_viscosity
        self.velocity_scale = s.velocity_scale or (np.sqrt(g * L) if g > 0 else 1.0)
        self.strain_rate_scale = s.strain_rate_scale or self.velocity_scale / L
        self.stress_scale = s.stress_scale or (
            self.density * g * L if g > 0 else rheology.reference_viscosity * self.strain_rate_scale)

        self._inv_dt = fem.Constant(mesh, PETSc.ScalarType(0.0 if dt is None else 1.0 / dt))
        self._r = fem.Constant(mesh, PETSc.ScalarType(self.r))
        self.dt = dt
        #: counts and total wall times (s) of the linear algebra, for the cost floor
        self.linear_algebra = dict(factorisations=0, factorisation_seconds=0.0,
                                   back_substitutions=0, back_substitution_seconds=0.0)
        self._build_boundary_data()
        self._build_forms(body_force)
        self._build_weights()
        self._assemble_transfer_matrices()
        self._assemble_operator()

    # ------------------------------------------------------------------ set-up
    def _check_conditions(self, conditions):
        require(isinstance(conditions, dict), "boundary_conditions", type(conditions).__name__,
                "must be a dict {facet tag: condition}")
        present = set(np.unique(self.facet_tags.values).tolist())
        for tag, condition in conditions.items():
            bc_kinds.check_condition(tag, condition)
            require(tag in present, f"boundary_conditions[{tag}]", type(condition).__name__,
                    f"facet tag {tag} is not in the mesh's facet tags {sorted(present)}")

    def _area(self):
        return fem.assemble_scalar(fem.form(fem.Constant(self.mesh, PETSc.ScalarType(1.0)) * ufl.dx))

    def _facets(self, tag):
        if tag in self._facet_override:
            return self._facet_override[tag]
        return self.facet_tags.indices[self.facet_tags.values == tag]

    def _build_boundary_data(self):
        self._dirichlet, self._velocity_functions, self._coulomb = {}, {}, []
        self._normal_axis = {}
        self._traction_tags = []
        for tag, condition in self.boundary_conditions.items():
            facets = self._facets(tag)
            if isinstance(condition, bc_kinds.CONSTRAINS_NORMAL):
                self._dirichlet[tag] = self._dirichlet_bc(tag, condition, facets)
            if isinstance(condition, bc_kinds.CoulombFriction):
                axis, sign = self._normal_axis[tag]
                self._coulomb.append(self._coulomb_part(tag, condition, facets, axis, sign))
            elif isinstance(condition, bc_kinds.Traction):
                self._traction_tags.append(tag)
        self._update_pressure_determination()

    def _dirichlet_bc(self, tag, condition, facets):
        """The Dirichlet condition of a part: both components, or the normal one."""
        fdim = self.mesh.topology.dim - 1
        W0 = self.W.sub(0)
        if isinstance(condition, (bc_kinds.NoSlip, bc_kinds.Velocity)):
            dofs = fem.locate_dofs_topological((W0, self.V), fdim, facets)
            value = self._velocity_functions.get(tag)
            if value is None:
                value = fem.Function(self.V)
                if isinstance(condition, bc_kinds.Velocity):
                    self._velocity_functions[tag] = value
                    self._interpolate_velocity(value, condition.value, tag)
            return fem.dirichletbc(value, dofs, W0)
        if len(facets):
            self._normal_axis[tag] = geometry.axis_aligned_normal(self.mesh, facets, tag)
        axis = self._normal_axis.get(tag, (0, 1))[0]  # an empty part constrains nothing
        Va, _ = W0.sub(axis).collapse()
        dofs = fem.locate_dofs_topological((W0.sub(axis), Va), fdim, facets)
        return fem.dirichletbc(fem.Function(Va), dofs, W0.sub(axis))

    @property
    def _bcs(self):
        return list(self._dirichlet.values())

    def _update_pressure_determination(self):
        constrained = set()
        for tag in self._dirichlet:
            constrained.update(self._facets(tag).tolist())
        self.pressure_is_determined = not self._exterior_facets().issubset(constrained)

    def _exterior_facets(self):
        from dolfinx.mesh import exterior_facet_indices
        tdim = self.mesh.topology.dim
        self.mesh.topology.create_connectivity(tdim - 1, tdim)
        return set(exterior_facet_indices(self.mesh.topology).tolist())

    def _interpolate_velocity(self, function, value, tag):
        if callable(value):
            function.interpolate(value)
        else:
            v = np.asarray(value, dtype=float)
            require(v.shape == (2,), f"boundary_conditions[{tag}].value", value,
                    "must be two numbers (m/s) or a callable x -> (2, N) array")
            function.interpolate(lambda x: np.tile(v[:, None], (1, x.shape[1])))

    def _coulomb_part(self, tag, condition, facets, axis, sign):
        fdim = self.mesh.topology.dim - 1
        nodes = np.asarray(fem.locate_dofs_topological(self.V, fdim, facets))
        tangent = 1 - axis
        mean_facet_length = self._boundary_length(tag) / len(facets)
        r_f = condition.r_f or self.settings.r_f or self.r / mean_facet_length
        return _CoulombPart(
            tag=tag, mu=condition.mu, eta_f=condition.eta_f, r_f=r_f,
            normal_axis=axis, normal_sign=sign, nodes=nodes,
            normal_dofs=self._V2W[2 * nodes + axis], tangent_dofs=self._V2W[2 * nodes + tangent],
            tangent_v_dofs=2 * nodes + tangent, lumped_mass=None,
            rhs_function=fem.Function(self.V),
            sigma_T=np.zeros(len(nodes)), delta=np.zeros(len(nodes)), sigma_n=np.zeros(len(nodes)))

    def _boundary_length(self, tag):
        ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=self.facet_tags)
        one = fem.Constant(self.mesh, PETSc.ScalarType(1.0))
        return fem.assemble_scalar(fem.form(one * ds(tag)))

    def _build_forms(self, body_force):
        (u, p), (v, q) = ufl.TrialFunctions(self.W), ufl.TestFunctions(self.W)
        rho = fem.Constant(self.mesh, PETSc.ScalarType(self.density))
        f = fem.Constant(self.mesh, PETSc.ScalarType(tuple(self.gravity)))
        ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=self.facet_tags)
        Dv = strain_rate(v)
        a = (rho * self._inv_dt * ufl.inner(u, v) + self._r * ufl.inner(deviatoric_strain_rate(u), Dv)
             - p * ufl.div(v) - q * ufl.div(u)) * ufl.dx
        force = rho * f if body_force is None else rho * f + body_force
        # the part of the right-hand side (31) fixed during one solve:
        # inertia, weight, tractions
        L_fixed = (rho * self._inv_dt * ufl.inner(self.u_old, v) + ufl.inner(force, v)) * ufl.dx
        for tag in self._traction_tags:
            value = self.boundary_conditions[tag].value
            if not isinstance(value, ufl.core.expr.Expr):
                value = fem.Constant(self.mesh, PETSc.ScalarType(tuple(np.asarray(value, float))))
            L_fixed += ufl.inner(value, v) * ds(tag)
        # the whole right-hand side as written in (31); the iteration applies
        # its multiplier terms as matrices (see _assemble_transfer_matrices),
        # and tests check both give the same vector
        L = L_fixed - ufl.inner(tensor_from_components(self.sigma_dev)
                                - self._r * tensor_from_components(self.gamma), Dv) * ufl.dx
        w_V = ufl.TrialFunction(self.V)
        slip_forms = {}
        for part in self._coulomb:
            t = 1 - part.normal_axis
            r_f = fem.Constant(self.mesh, PETSc.ScalarType(part.r_f))
            a += r_f * u[t] * v[t] * ds(part.tag)
            L += part.rhs_function[t] * v[t] * ds(part.tag)
            slip_forms[part.tag] = fem.form(w_V[t] * v[t] * ds(part.tag))
        self._a, self._L, self._L_fixed = fem.form(a), fem.form(L), fem.form(L_fixed)
        # (tau -> -int tau:D(v)), (r_f delta + sigma_T -> boundary term)
        self._stress_form = fem.form(-ufl.inner(tensor_from_components(ufl.TrialFunction(self.Q)), Dv) * ufl.dx)
        self._slip_forms = slip_forms
        vv = ufl.TestFunction(self.V)
        self._boundary_mass_forms = {
            part.tag: fem.form(vv[1 - part.normal_axis] * ds(part.tag)) for part in self._coulomb}
        self._dg_mass_form = fem.form(ufl.TestFunction(self.Qs) * ufl.dx)
        # P1 pressure -> DG1 nodes is an injection (the same vertex of each cell)
        qs_cells = self.Qs.dofmap.list.array.reshape(-1, 3)
        p_cells = self.P.dofmap.list.array.reshape(-1, 3)
        self._pressure_to_dg = np.empty(qs_cells.size, dtype=np.int64)
        self._pressure_to_dg[qs_cells.ravel()] = p_cells.ravel()
        # (A_c M_c^{-1}) per cell, times the node-wise recombination: fixed by the topology
        n = self.Qs.dofmap.index_map.size_local
        cells = qs_cells
        local = np.broadcast_to(3.0 * (4.0 * np.eye(3) - 1.0), (len(cells), 3, 3))
        rows = np.repeat(cells[:, :, None], 3, axis=2).ravel()
        cols = np.repeat(cells[:, None, :], 3, axis=1).ravel()
        inverse_mass = sum(sparse.csr_matrix((local.ravel(), (3 * rows + k, 3 * cols + k)), shape=(3 * n, 3 * n))
                           for k in range(3))
        recombine = sparse.kron(sparse.identity(n),
                                np.array([[-0.5, 0.5, 0.0], [0.5, -0.5, 0.0], [0.0, 0.0, -0.5]]))
        self._unit_projection = (inverse_mass @ recombine).tocsr()
        self._dg_cell_of_node = np.empty(n, dtype=np.int64)
        self._dg_cell_of_node[cells.ravel()] = np.repeat(np.arange(len(cells)), 3)

    def _assemble_transfer_matrices(self):
        """Matrices of the multiplier terms of (31) and of ``u -> D(u)`` at the DG1 nodes (once per geometry).

        ``D(u)`` of a P2 velocity is linear on each (affine) triangle, so its
        DG1 interpolation is its L2 projection ``M^{-1} B u``; the DG1 mass
        matrix is block diagonal, ``M_c^{-1} = (3 / A_c) (4 I - J)`` per cell.
        ``B`` (the deviator of ``D(u)`` tested with DG1) is the transpose of
        the stress matrix ``S`` (``-int T(tau):D(v)``) recombined node by
        node: rows ``(xx, yy, xy)`` of ``B`` are ``(-S_xx + S_yy, -S_yy + S_xx, -S_xy) / 2``
        of ``S^T`` (the ``xy`` column of ``S`` carries the factor 2 of ``T:D``).
        """
        def scipy_matrix(form):
            A = self._transfer_petsc.get(id(form))
            if A is None:
                A = self._transfer_petsc[id(form)] = fem_petsc.create_matrix(form)
            A.zeroEntries()
            fem_petsc.assemble_matrix(A, form)
            A.assemble()
            indptr, indices, data = A.getValuesCSR()
            return sparse.csr_matrix((data, indices, indptr), shape=A.getSize())

        self._stress_matrix = scipy_matrix(self._stress_form)
        for part in self._coulomb:
            part.slip_matrix = scipy_matrix(self._slip_forms[part.tag])
        self._stress_matrix_T = self._stress_matrix.T.tocsr()
        area = np.abs(geometry.signed_areas(self.mesh))
        self._dg_inverse_area = np.repeat(1.0 / area[self._dg_cell_of_node], 3)

    def _strain_rate_at_nodes(self, x):
        """``D(u)`` deviator at the DG1 nodes from the mixed solution vector (exact: see above)."""
        return self._dg_inverse_area * (self._unit_projection @ (self._stress_matrix_T @ x))

    def _build_weights(self):
        """Lumped masses: DG1 nodes (area/3 per triangle node) and Coulomb boundary nodes."""
        self._dg_weights = fem.assemble_vector(self._dg_mass_form).array.copy()
        for part in self._coulomb:
            m = fem.assemble_vector(self._boundary_mass_forms[part.tag]).array
            part.lumped_mass = m[part.tangent_v_dofs].copy()
        # weights that make the multiplier vector's Euclidean norm an L2 norm in Pa m
        w = np.sqrt(self._dg_weights)
        tensor = (w[:, None] * np.array([1.0, 1.0, np.sqrt(2.0)])[None]).ravel()
        parts = [np.sqrt(part.lumped_mass) for part in self._coulomb]
        self._multiplier_weights = np.concatenate([tensor, tensor] + [x for x in parts for _ in (0, 1)] + [w])

    def _assemble_operator(self):
        """Assemble and factorise the step-1 operator (once per mesh geometry, dt, r, r_f, constraints)."""
        t0 = time.perf_counter()
        if not hasattr(self, "A"):
            self.A = fem_petsc.create_matrix(self._a)
            self.A0 = fem_petsc.create_matrix(self._a) if self._coulomb else None
            self.b = fem_petsc.create_vector(self._L)
            self.b_raw, self.reaction, self.x = self.b.duplicate(), self.b.duplicate(), self.b.duplicate()
            self.b_fixed, self.lifting = self.b.duplicate(), self.b.duplicate()
            self.ksp = PETSc.KSP().create(self.mesh.comm)
            self.ksp.setType("preonly")
            self.ksp.getPC().setType("lu")
            self.ksp.getPC().setFactorSolverType("mumps")
            self.ksp.setErrorIfNotConverged(True)
        self.A.zeroEntries()
        fem_petsc.assemble_matrix(self.A, self._a, bcs=self._bcs)
        self.A.assemble()
        if self.A0 is not None:
            self.A0.zeroEntries()
            fem_petsc.assemble_matrix(self.A0, self._a)
            self.A0.assemble()
        self.ksp.setOperators(self.A)
        pc = self.ksp.getPC()
        if not self.pressure_is_determined:
            # pressure known up to a constant: let MUMPS detect the null pivot,
            # then fix the constant by a zero mean
            pc.setFactorSetUpSolverType()
            pc.getFactorMatrix().setMumpsIcntl(24, 1)
            pc.getFactorMatrix().setMumpsIcntl(25, 0)
        self.ksp.setUp()
        self.factorisation_time = time.perf_counter() - t0
        self.linear_algebra["factorisations"] += 1
        self.linear_algebra["factorisation_seconds"] += self.factorisation_time
        self._assemble_lifting()

    def _assemble_lifting(self):
        """``-A g`` of the Dirichlet data ``g`` (independent of the right-hand side, so once per operator)."""
        with self.lifting.localForm() as loc:
            loc.set(0.0)
        fem_petsc.apply_lifting(self.lifting, [self._a], bcs=[self._bcs])
        self.lifting.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)

    # ------------------------------------------------------------- public API
    def destroy(self):
        """Free the PETSc matrices, vectors and the factorisation (the problem is unusable after).

        A moving-domain run builds a new problem at every remeshing; without
        this each old factorisation stays in memory (measured: 4.5 MB per
        remesh on a 1 cm mesh, 20 GB after 1100 steps of the 16 deg mu(I) run).
        """
        for A in getattr(self, "_transfer_petsc", {}).values():
            A.destroy()
        self._transfer_petsc = {}
        for name in ("ksp", "A", "A0", "b", "b_raw", "reaction", "x", "b_fixed", "lifting"):
            obj = getattr(self, name, None)
            if obj is not None:
                obj.destroy()
            if hasattr(self, name):
                delattr(self, name)

    def set_time_step(self, dt, refactorise=True):
        """Change the time step (s; ``None`` for steady); refactorise unless the caller will (``update_geometry``)."""
        if dt is not None:
            require_positive("dt", dt)
        self.dt = dt
        self._inv_dt.value = 0.0 if dt is None else 1.0 / dt
        if refactorise:
            self._assemble_operator()

    def update_geometry(self):
        """Re-assemble everything that depends on the node positions, after the mesh moved.

        The topology and the boundary parts are unchanged (same forms, no
        recompilation); the operator is re-assembled and refactorised.
        """
        self._build_weights()
        self._assemble_transfer_matrices()
        self._assemble_operator()

    def set_part_facets(self, tag, facets, refactorise=True):
        """Change the facets of a Dirichlet-type part (``NoSlip``, ``Velocity``, ``FrictionlessSlip``).

        This is how a moving constraint such as the lifted gate is imposed:
        the part shrinks as the gate rises.  Coulomb and traction parts carry
        boundary integrals fixed at construction and cannot be changed.
        """
        condition = self.boundary_conditions.get(tag)
        require(isinstance(condition, (bc_kinds.NoSlip, bc_kinds.Velocity, bc_kinds.FrictionlessSlip)),
                "tag", tag, "set_part_facets applies to NoSlip, Velocity or FrictionlessSlip parts")
        self._facet_override[tag] = np.asarray(facets, dtype=np.int32)
        self._dirichlet[tag] = self._dirichlet_bc(tag, condition, self._facet_override[tag])
        self._update_pressure_determination()
        if refactorise:
            self._assemble_operator()

    def set_previous_velocity(self, value):
        """Set ``u^{k-1}`` from a V function or an array of V dof values."""
        array = value.x.array if isinstance(value, fem.Function) else np.asarray(value)
        self.u_old.x.array[:] = array

    def accept_step(self):
        """End a time step: ``u^{k-1} <- u^k``."""
        self.u_old.x.array[:] = self.u.x.array

    def set_boundary_velocity(self, tag, value):
        """Change the data of a :class:`~solver.boundary.Velocity` part (no refactorisation)."""
        require(tag in self._velocity_functions, "tag", tag, "is not a Velocity boundary part")
        self._interpolate_velocity(self._velocity_functions[tag], value, tag)
        self._assemble_lifting()

    def solve(self):
        """Run the ALG iteration from the current state; return a :class:`SolveResult`.

        Raises :class:`ConvergenceError` (with the result attached) when the
        tolerance is not met within ``max_iterations`` and
        ``settings.raise_on_failure`` is true.
        """
        s, t0 = self.settings, time.perf_counter()
        history = {name: [] for name in CRITERIA}
        sigma = self.sigma_dev.x.array.reshape(-1, 3)
        gamma = self.gamma.x.array.reshape(-1, 3)
        omega = np.sqrt(self._dg_weights.sum())
        converged, n = False, 0
        self._assemble_fixed_rhs()
        if s.warm_start == "extrapolated" and len(self._solved_multipliers) == 2 and self._p_relaxed is not None:
            last, before = self._solved_multipliers
            self._set_multiplier_vector(2.0 * last - before, weighted=False)
        mixing = AndersonAcceleration(s.anderson_depth) if s.accelerator == "anderson" else None
        for n in range(1, s.max_iterations + 1):
            u_prev = self.u.x.array.copy()
            z = self._multiplier_vector() if mixing is not None and self._p_relaxed is not None else None
            self._solve_stokes_step()
            D = self._D_nodes.x.array.reshape(-1, 3)
            # the relaxations start from the second iteration on this mesh
            relax = self._p_relaxed is not None
            if not relax:
                self._p_relaxed = self._p_nodes.x.array.copy()
            else:
                self._p_relaxed += s.pressure_relaxation * (self._p_nodes.x.array - self._p_relaxed)
            p = self._p_relaxed
            eta = self.rheology.viscosity(law.tensor_norm(D), p)
            kappa = self.rheology.yield_limit(p)
            gamma_new = law.strain_rate_multiplier(sigma + self.r * D, eta, kappa, self.r)
            gamma_change = gamma_new - gamma
            sigma += self.r * (D - gamma_new)
            gamma[:] = gamma_new
            slip = self._friction_step(relax)
            if z is not None:
                self._set_multiplier_vector(mixing.update(z, self._multiplier_vector()))

            D_norm = self._l2(D)
            history["strain_rate"].append(
                self._l2(D - gamma) / (D_norm + self.strain_rate_scale * omega))
            history["stress"].append(
                self.r * self._l2(gamma_change) / (self._l2(sigma) + self.stress_scale * omega))
            du = np.abs(self.u.x.array - u_prev).max(initial=0.0)
            history["velocity"].append(du / (np.abs(self.u.x.array).max(initial=0.0) + self.velocity_scale))
            history["slip"].append(slip)
            history["pressure"].append(float(np.sqrt(self._dg_weights @ (self._p_nodes.x.array - p) ** 2))
                                       / (float(np.sqrt(self._dg_weights @ p ** 2)) + self.stress_scale * omega))
            if n >= s.min_iterations and max(h[-1] for h in history.values()) <= s.tol:
                converged = True
                break
        if self._p_relaxed is not None:
            self._solved_multipliers = [self._multiplier_vector(weighted=False)] + self._solved_multipliers[:1]
        result = SolveResult(converged, n, {k: np.asarray(v) for k, v in history.items()},
                             time.perf_counter() - t0, mixing.restarts if mixing is not None else 0)
        if not converged and s.raise_on_failure:
            raise ConvergenceError(
                f"augmented Lagrangian iteration did not converge in {n} iterations "
                f"(tol = {s.tol:g}, r = {self.r:g} Pa s); final residuals "
                + ", ".join(f"{k} = {v:.3g}" for k, v in result.final_residuals.items()), result)
        return result

    # -------------------------------------------------------------- the steps
    def _assemble_fixed_rhs(self):
        """The right-hand side terms that stay fixed during one solve (``u^{k-1}``, weight, tractions)."""
        with self.b_fixed.localForm() as loc:
            loc.set(0.0)
        fem_petsc.assemble_vector(self.b_fixed, self._L_fixed)

    def assembled_rhs(self):
        """The right-hand side of (31) assembled from its UFL form (reference for the matrix version)."""
        b = fem_petsc.create_vector(self._L)
        fem_petsc.assemble_vector(b, self._L)
        out = b.array.copy()
        b.destroy()
        return out

    def _solve_stokes_step(self):
        """Step 1 (31)-(32): the right-hand side, back-substitution, ``u``, ``p``, and ``D(u)``, ``p`` at the DG1 nodes."""
        b_raw = self.b_raw.array
        b_raw[:] = self.b_fixed.array
        b_raw += self._stress_matrix @ (self.sigma_dev.x.array - self.r * self.gamma.x.array)
        for part in self._coulomb:
            b_raw += part.slip_matrix @ part.rhs_function.x.array
        self.b.array[:] = b_raw + self.lifting.array
        fem_petsc.set_bc(self.b, self._bcs)
        t0 = time.perf_counter()
        self.ksp.solve(self.b, self.x)
        self.linear_algebra["back_substitutions"] += 1
        self.linear_algebra["back_substitution_seconds"] += time.perf_counter() - t0
        x = self.x.array
        self.w.x.array[:] = x
        self.u.x.array[:] = x[self._V2W]
        p = x[self._P2W]
        if not self.pressure_is_determined:
            p = p - self._mean_pressure(p)
        self.p.x.array[:] = p
        self._D_nodes.x.array[:] = self._strain_rate_at_nodes(x)
        self._p_nodes.x.array[:] = p[self._pressure_to_dg]

    def _mean_pressure(self, p):
        if not hasattr(self, "_p_mass"):
            self._p_mass = fem.assemble_vector(fem.form(ufl.TestFunction(self.P) * ufl.dx)).array.copy()
        return float(self._p_mass @ p / self._p_mass.sum())

    def _friction_step(self, relax):
        """Steps 2-3 on the Coulomb parts: (34) and the sigma_T update; returns the slip criterion.

        ``relax``: relax sigma_n (``settings.normal_stress_relaxation``) from its last value."""
        if not self._coulomb:
            return 0.0
        self.A0.mult(self.x, self.reaction)
        self.reaction.axpy(-1.0, self.b_raw)
        R, x = self.reaction.array, self.x.array
        change2 = norm2 = length = 0.0
        omega = self.settings.normal_stress_relaxation
        for part in self._coulomb:
            reaction = part.normal_sign * R[part.normal_dofs] / part.lumped_mass
            part.sigma_n = reaction if omega == 1.0 or not relax else part.sigma_n + omega * (reaction - part.sigma_n)
            u_T = x[part.tangent_dofs]
            delta = law.slip_multiplier(part.sigma_T - part.r_f * u_T, part.sigma_n,
                                        part.mu, part.eta_f, part.r_f)
            change = -part.r_f * (u_T - delta)
            part.sigma_T = part.sigma_T + change
            part.delta = delta
            part.rhs_function.x.array[part.tangent_v_dofs] = part.r_f * delta + part.sigma_T
            change2 += part.lumped_mass @ change ** 2
            norm2 += part.lumped_mass @ part.sigma_T ** 2
            length += part.lumped_mass.sum()
        return np.sqrt(change2) / (np.sqrt(norm2) + self.stress_scale * np.sqrt(length))

    def _multiplier_vector(self, weighted=True):
        """``(sigma', r gamma, [sigma_T, r_f delta] per Coulomb part, p_bar)``, weighted (see :mod:`solver.acceleration`)."""
        pieces = [self.sigma_dev.x.array, self.r * self.gamma.x.array]
        for part in self._coulomb:
            pieces += [part.sigma_T, part.r_f * part.delta]
        pieces.append(self._p_relaxed)
        z = np.concatenate(pieces)
        return z * self._multiplier_weights if weighted else z

    def _set_multiplier_vector(self, z, weighted=True):
        if weighted:
            z = z / self._multiplier_weights
        n = len(self.sigma_dev.x.array)
        self.sigma_dev.x.array[:] = z[:n]
        self.gamma.x.array[:] = z[n:2 * n] / self.r
        offset = 2 * n
        for part in self._coulomb:
            m = len(part.sigma_T)
            part.sigma_T = z[offset:offset + m].copy()
            part.delta = z[offset + m:offset + 2 * m] / part.r_f
            part.rhs_function.x.array[part.tangent_v_dofs] = part.r_f * part.delta + part.sigma_T
            offset += 2 * m
        self._p_relaxed[:] = z[offset:]

    def _l2(self, A):
        """L2 norm over the domain of ``||A||`` for DG1 nodal tensors (lumped quadrature)."""
        return float(np.sqrt(self._dg_weights @ law.tensor_norm(A) ** 2))

    # ------------------------------------------------------------------ state
    def state(self):
        """Copies of every array the next :meth:`solve` starts from.

        With :meth:`restore` this retries a step from where it began (a cut
        time step) or continues a run from a checkpoint on the same mesh.
        """
        return dict(
            functions={name: getattr(self, name).x.array.copy() for name in _STATE_FUNCTIONS},
            solution=self.x.array.copy(),
            relaxed_pressure=None if self._p_relaxed is None else self._p_relaxed.copy(),
            solved_multipliers=[z.copy() for z in self._solved_multipliers],
            coulomb={part.tag: (part.sigma_T.copy(), part.delta.copy(), part.sigma_n.copy())
                     for part in self._coulomb})

    def restore(self, state):
        """Set the state saved by :meth:`state` (of this problem, or of one on an identical mesh)."""
        for name, values in state["functions"].items():
            getattr(self, name).x.array[:] = values
        self.x.array[:] = state["solution"]
        self._p_relaxed = None if state["relaxed_pressure"] is None else state["relaxed_pressure"].copy()
        self._solved_multipliers = [z.copy() for z in state["solved_multipliers"]]
        for tag, (sigma_T, delta, sigma_n) in state["coulomb"].items():
            self.set_coulomb_state(tag, sigma_T, delta)
            next(part for part in self._coulomb if part.tag == tag).sigma_n = sigma_n.copy()

    # ----------------------------------------------------------------- output
    def coulomb_state(self):
        """``{tag: CoulombState}`` of the Coulomb parts: normal axis, node coordinates (n, 2),
        ``sigma_n``, ``sigma_T`` (Pa), ``delta`` and ``u_T`` (m/s) at the part's P2 nodes."""
        xy = self.V.tabulate_dof_coordinates()[:, :2]
        return {part.tag: CoulombState(part.normal_axis, xy[part.nodes], part.sigma_n.copy(),
                                       part.sigma_T.copy(), part.delta.copy(),
                                       self.x.array[part.tangent_dofs].copy())
                for part in self._coulomb}

    def set_coulomb_state(self, tag, sigma_T, delta):
        """Set the tangential stress sigma_T (Pa) and slip multiplier delta (m/s) of a Coulomb part."""
        for part in self._coulomb:
            if part.tag == tag:
                part.sigma_T = np.array(sigma_T, dtype=float).reshape(len(part.nodes))
                part.delta = np.array(delta, dtype=float).reshape(len(part.nodes))
                part.rhs_function.x.array[part.tangent_v_dofs] = part.r_f * part.delta + part.sigma_T
                return
        raise ParameterError("tag", tag, "is not a CoulombFriction boundary part")

    def nodal_fields(self):
        """Fields at the DG1 nodes: coordinates ``x`` (n, 2), ``D`` and ``sigma_dev`` (n, 3),
        ``pressure`` (n,) and the derived fields of :meth:`Rheology.derived_fields`."""
        D = self._D_nodes.x.array.reshape(-1, 3).copy()
        p = self._p_nodes.x.array.copy()
        sigma = self.sigma_dev.x.array.reshape(-1, 3).copy()
        out = dict(x=self.Qs.tabulate_dof_coordinates()[:, :2], D=D, pressure=p, sigma_dev=sigma)
        out.update(self.rheology.derived_fields(D, p, sigma))
        return out

    @property
    def num_dofs(self):
        return self.W.dofmap.index_map.size_local * self.W.dofmap.index_map_bs

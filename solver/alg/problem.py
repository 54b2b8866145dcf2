r"""A viscoplastic flow problem on a fixed mesh: its spaces, its state and its step solvers (Appendix 7).

One nonlinear problem -- steady (no inertia) or one backward-Euler step
(26)-(30) -- on a fixed DOLFINx mesh: momentum (31) with the flowing law
(7)-(9) (a constant or mu(I) viscosity, the Drucker–Prager yield limit
``kappa(p)``), incompressibility (32), and on the Coulomb parts no
penetration with the regularised friction (25).  Two step solvers solve it
(``settings.step_solver``), on the same discrete problem:

- ``"alg"``: the decomposition-coordination / augmented Lagrangian iteration
  of Appendix 7.2 (:class:`~solver.alg.iteration.AugmentedLagrangianIteration`);
- ``"newton"``: the semismooth Newton augmented Lagrangian method
  (:class:`~solver.alg.newton.NewtonStepSolver`).

The material-derivative term ``u . grad u`` of (26) is absent: the time
stepper moves the mesh with the material (Lagrangian/ALE frame).

Spaces (Appendix 7.2): velocity continuous P2, pressure continuous P1,
``sigma'`` and ``gamma`` discontinuous P1 stored as ``(xx, yy, xy)``,
``sigma_T`` and ``delta`` on the P2 nodes of each Coulomb boundary part
(one tangential component per node in 2-D).

The normal stress ``sigma_n`` of the friction law is the reaction of the
no-penetration constraint: the residual of the unconstrained equations at the
constrained normal velocity dofs, divided by the lumped boundary mass of each
node.  At convergence it is the normal component of ``sigma n`` in the sense
of the weak form (on a resting column it equals minus the weight of the
column above the node per unit area).

:class:`ViscoplasticProblem` holds the state; its collaborators each own one role:

- :class:`~solver.alg.constraints.DirichletConstraints`: the Dirichlet parts;
- :class:`~solver.alg.coulomb.CoulombBoundary`: one Coulomb part, its terms of (31) and its step (34);
- :class:`~solver.alg.forms.Step1Forms`: the forms of (31)-(32), compiled once;
- :class:`~solver.alg.forms.DG1Projection`: ``D(u)`` and ``p`` at the DG1 nodes, and their quadrature;
- :class:`~solver.alg.operator.Step1Operator`: the ALG's matrices, factorisation, back-substitutions;
- :class:`~solver.alg.multipliers.MultiplierVector`: the multipliers as one vector (the accelerator's variable).
"""
from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from solver.alg.arguments import check_arguments, check_prescribed_velocities
from solver.alg.augmentation import Augmentation
from solver.alg.constraints import DirichletConstraints
from solver.alg.coulomb import CoulombBoundary, CoulombState, SettingsNormalStressRelaxation  # noqa: F401  (CoulombState: public)
from solver.alg.friction_rules import friction_augmentation_for
from solver.alg.forms import DG1Projection, Step1Forms, velocity_mass_diagonal
from solver.alg.iteration import AugmentedLagrangianIteration
from solver.alg.multipliers import MultiplierVector
from solver.alg.newton import NewtonStepSolver
from solver.alg.operator import Step1Operator
from solver.alg.settings import AlgorithmSettings, SolveResult  # noqa: F401  (SolveResult: the result of solve)
from solver.errors import ConvergenceError, ParameterError, require, require_positive
from solver.physics import boundary as bc_kinds
from solver.physics.rheology import Rheology

#: The functions that carry a problem's state from one solve to the next.
_STATE_FUNCTIONS = ("w", "u", "p", "u_old", "sigma_dev", "gamma", "_D_nodes", "_p_nodes", "viscosity_nodes")

#: The step solver of each ``AlgorithmSettings.step_solver``: made with the problem, owning its method.
STEP_SOLVER_CLASSES = {"alg": AugmentedLagrangianIteration, "newton": NewtonStepSolver}


class ViscoplasticProblem:
    """A viscoplastic (Drucker–Prager, constant-eta or mu(I)) flow problem on a DOLFINx mesh.

    Args:
        mesh: a 2-D ``dolfinx.mesh.Mesh`` (serial).
        facet_tags: ``dolfinx.mesh.MeshTags`` of the boundary facets.
        rheology: :class:`solver.physics.rheology.Rheology`.
        boundary_conditions: ``{tag: condition}`` with conditions from
            :mod:`solver.physics.boundary`; untagged exterior facets are stress free.
            Where two Dirichlet parts (``NoSlip``, ``Velocity``, and the
            normal component of ``FrictionlessSlip``, ``CoulombFriction``)
            share a node -- a corner -- the part listed last wins: list a
            lid ``Velocity`` first for fixed corners, last for moving ones.
        density: rho in kg/m^3, required (no default: the inertia, the
            body force and the stress scale of the convergence floors scale
            with it), e.g. ``TABLE1["rho"]`` = 1550 for the paper's beads.
        gravity: body acceleration f in m/s^2 (2 numbers), required, e.g.
            ``gravity_vector(theta_deg)`` on an incline or ``(0.0, 0.0)``;
            the body force is ``rho f``.
        body_force: optional extra body force in N/m^3 (UFL expression).
        dt: time step in s for one backward-Euler step (26) with inertia
            ``rho (u - u_old)/dt``; ``None`` for the steady problem.
        settings: :class:`AlgorithmSettings`.
        normal_stress_relaxation: where each solve reads omega_n of the
            Coulomb threshold, once: an object with a method ``omega_n()``
            (then ``settings.normal_stress_relaxation`` must stay 1); ``None``:
            ``settings.normal_stress_relaxation`` at each solve
            (:class:`~solver.alg.coulomb.SettingsNormalStressRelaxation`).

    The state (``u``, ``p``, ``sigma'``, ``gamma``, ``sigma_T``, ``delta``)
    persists between calls of :meth:`solve`, so each solve warm-starts from
    the previous one.

    Collaborators (see the module docstring): ``constraints``,
    ``coulomb_parts`` (in the order of ``boundary_conditions``), ``forms``,
    ``dg1``, ``operator``, ``multipliers``, ``step_solver`` (the ALG
    iteration or the Newton step solver, :data:`STEP_SOLVER_CLASSES`) and
    ``normal_stress_relaxation`` (where omega_n comes from).
    """

    def __init__(self, mesh, facet_tags, rheology: Rheology, boundary_conditions, *,
                 density=None, gravity=None, body_force=None, dt=None,
                 settings: Optional[AlgorithmSettings] = None, normal_stress_relaxation=None):
        # every argument checked before anything is built (solver.alg.arguments)
        gravity = check_arguments(mesh, facet_tags, rheology, boundary_conditions, density, gravity, body_force,
                                  dt, settings)
        require(normal_stress_relaxation is None or callable(getattr(normal_stress_relaxation, "omega_n", None)),
                "normal_stress_relaxation", normal_stress_relaxation,
                "must be None or an object with a method omega_n() returning omega_n in (0, 1]")
        require(normal_stress_relaxation is None or settings is None or settings.normal_stress_relaxation == 1.0,
                "settings.normal_stress_relaxation", getattr(settings, "normal_stress_relaxation", None),
                "must stay 1 when a normal_stress_relaxation object gives omega_n (one owner of omega_n)")
        self.mesh, self.facet_tags, self.rheology = mesh, facet_tags, rheology
        self.density = float(density)
        self.gravity = gravity
        self.body_force = body_force
        self.settings = settings or AlgorithmSettings()
        #: where each solve reads omega_n of the Coulomb threshold (an object with a method omega_n())
        self.normal_stress_relaxation = (SettingsNormalStressRelaxation(self) if normal_stress_relaxation is None
                                         else normal_stress_relaxation)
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
        self._D_nodes = fem.Function(self.Q)    # deviator of D(u) of step 1 at the DG1 nodes
        self._p_nodes = fem.Function(self.Qs)   # p of step 1 at the DG1 nodes
        self._p_relaxed = None                  # p_bar at the DG1 nodes; None until the first iteration

        L = self._length = np.sqrt(self._area())
        g = float(np.linalg.norm(gravity))
        s = self.settings
        self.r = s.r if s.r is not None else rheology.reference_viscosity
        self.dg1 = DG1Projection(self.W, self.P, self.Q, self.Qs, s.multiplier_points, (self.V, self._V2W))
        self.augmentation = Augmentation(mesh, self.dg1.cells, self.dg1.cell_of_node, uniform=self.r, local=s.augmentation == "local",
                                         density=self.density)
        #: eta at the DG1 nodes after the last solve (Pa s): sets the local augmentation of the next step
        self.viscosity_nodes = fem.Function(self.Qs, name="viscosity")
        self.viscosity_nodes.x.array[:] = rheology.reference_viscosity
        self.dt = dt
        self.constraints = DirichletConstraints(self.W, self.V, facet_tags, self.boundary_conditions)
        check_prescribed_velocities(self.constraints)   # before a NaN lid speed sets the velocity scale
        self.velocity_scale = s.velocity_scale or (np.sqrt(g * L) if g > 0 else self._driving_speed())
        self.strain_rate_scale = s.strain_rate_scale or self.velocity_scale / L
        self.acceleration_scale = g if g > 0 else self.velocity_scale ** 2 / L
        self.stress_scale = s.stress_scale or (
            self.density * g * L if g > 0 else rheology.reference_viscosity * self.strain_rate_scale)
        ds = ufl.Measure("ds", domain=mesh, subdomain_data=facet_tags)
        free_facets = self.constraints.free_facets()
        self.coulomb_parts = [
            CoulombBoundary(tag, condition, self.constraints.facets(tag), self.constraints.normal_axis[tag],
                            self.W, self.V, self._V2W, ds, r=self.r,
                            friction_augmentation=friction_augmentation_for(condition, s), free_facets=free_facets)
            for tag, condition in self.boundary_conditions.items()
            if isinstance(condition, bc_kinds.CoulombFriction)]
        self.forms = Step1Forms(
            self.W, density=self.density, gravity=gravity, body_force=body_force, dt=dt,
            # a uniform r stays a Constant (see CoulombBoundary.step1_terms: run-to-run round-off otherwise)
            r=self.augmentation.field if self.augmentation.local else self.r,
            u_old=self.u_old, sigma_dev=self.sigma_dev, gamma=self.gamma, ds=ds, coulomb_parts=self.coulomb_parts,
            tractions={tag: condition.value for tag, condition in self.boundary_conditions.items()
                       if isinstance(condition, bc_kinds.Traction)})
        self.multipliers = MultiplierVector(self.sigma_dev, self.gamma, self.augmentation.tensor, self.coulomb_parts)
        # A0 (the operator without constraints) serves only the reactions at the Coulomb parts' normal dofs
        self.operator = Step1Operator(
            self.forms.bilinear, self.forms.rhs, self.constraints,
            reaction_dofs=np.concatenate([part.normal_dofs for part in self.coulomb_parts])
            if self.coulomb_parts else None, factorisation=s.factorisation)
        #: the step solver of ``settings.step_solver`` (:data:`STEP_SOLVER_CLASSES`), made at the first geometry
        #: update (the Newton solver needs the Coulomb parts' boundary matrices): its hooks are ``prepare``,
        #: ``boundary_velocity_changed``, ``solve``, ``linear_algebra`` and ``destroy``
        self.step_solver = None
        self.update_geometry()

    # ------------------------------------------------------------------ set-up
    def _driving_speed(self):
        """Without gravity, the velocity scale of the convergence floors: the largest prescribed speed."""
        speed = self.constraints.largest_prescribed_speed()
        require(speed > 0, "settings.velocity_scale", self.settings.velocity_scale,
                "gravity is zero and no Velocity part prescribes a speed: give the velocity scale (m/s) "
                "of the convergence tests in AlgorithmSettings")
        return speed

    def _area(self):
        return fem.assemble_scalar(fem.form(fem.Constant(self.mesh, PETSc.ScalarType(1.0)) * ufl.dx))

    # ------------------------------------------------------------- public API
    def destroy(self):
        """Free the PETSc matrices, vectors and the factorisation (the problem is unusable after).

        A moving-domain run builds a new problem at every remeshing; without
        this each old factorisation stays in memory (measured: 4.5 MB per
        remesh on a 1 cm mesh, 20 GB after 1100 steps of the 16 deg mu(I) run).
        """
        for owner in (getattr(self, "dg1", None), *getattr(self, "coulomb_parts", ()),
                      getattr(self, "forms", None), getattr(self, "operator", None),
                      getattr(self, "step_solver", None)):
            if owner is not None:
                owner.destroy()

    def set_time_step(self, dt, refactorise=True):
        """Change the time step (s; ``None`` for steady); refactorise unless the caller will (``update_geometry``)."""
        if dt is not None:
            require_positive("dt", dt)
        self.dt = dt
        self.forms.set_time_step(dt)
        if refactorise:
            self._update_augmentation()
            self._assemble_operators()

    def update_geometry(self):
        """Re-assemble everything that depends on the node positions, after the mesh moved.

        The topology and the boundary parts are unchanged (same forms, no
        recompilation); the operator is re-assembled and refactorised.
        """
        self.dg1.update_geometry()
        self._velocity_mass = velocity_mass_diagonal(self.V)
        for part in self.coulomb_parts:
            part.update_geometry()
        self.multipliers.update_weights(self.dg1.weights)
        self._update_augmentation()
        self._assemble_operators()

    def set_step_solver(self, step_solver):
        """Solve the next steps with another step solver (``"alg"`` or ``"newton"``, checked by the settings),
        from the current state; its operators are made on the current geometry."""
        self.settings = dataclasses.replace(self.settings, step_solver=step_solver)
        if self.step_solver is not None and not isinstance(self.step_solver, STEP_SOLVER_CLASSES[step_solver]):
            # its costs so far stay counted (folded into the operator's, which outlives it; before this the
            # Newton solver's were dropped when a run swapped back to the ALG)
            self.operator.linear_algebra = self.linear_algebra
            self.step_solver.destroy()
            self.step_solver = None
        self._assemble_operators()

    def _assemble_operators(self):
        """The step solver's operators on the current geometry, dt and parts: the ALG's step-1 factorisation,
        or the Newton solver's fixed blocks (it factorises at each of its steps)."""
        if self.step_solver is None:
            self.step_solver = STEP_SOLVER_CLASSES[self.settings.step_solver](self)
        self.step_solver.prepare()

    def _update_augmentation(self):
        """r (and r_f) for the next solve from the last viscosity, the geometry and dt (before a factorisation)."""
        self.augmentation.update(self.viscosity_nodes.x.array, self.dg1.cell_heights, self.dt)
        for part in self.coulomb_parts:
            part.update_augmentation(self.augmentation.cell_values, self.dg1.cell_heights, self.density, self.dt)

    def set_part_facets(self, tag, facets, refactorise=True):
        """Change the facets of a Dirichlet-type part (``NoSlip``, ``Velocity``, ``FrictionlessSlip``).

        This is how a moving constraint such as the lifted gate is imposed:
        the part shrinks as the gate rises.  Coulomb and traction parts carry
        boundary integrals fixed at construction and cannot be changed.
        """
        self.constraints.set_part_facets(tag, facets)
        if refactorise:
            self._assemble_operators()

    def set_previous_velocity(self, value):
        """Set ``u^{k-1}`` from a V function or an array of V dof values."""
        array = value.x.array if isinstance(value, fem.Function) else np.asarray(value)
        self.u_old.x.array[:] = array

    def accept_step(self):
        """End a time step: ``u^{k-1} <- u^k``."""
        self.u_old.x.array[:] = self.u.x.array

    def set_boundary_velocity(self, tag, value):
        """Change the data of a :class:`~solver.physics.boundary.Velocity` part (no refactorisation); the value obeys
        :class:`~solver.physics.boundary.Velocity`'s rules (two finite numbers, or a callable)."""
        bc_kinds.Velocity(value)
        self.constraints.set_velocity(tag, value)
        self.step_solver.boundary_velocity_changed()

    def solve(self):
        """Solve one step (or the steady problem) from the current state with the settings' step solver: the
        ALG iteration (:class:`~solver.alg.iteration.AugmentedLagrangianIteration`) or the Newton step solver
        (:class:`~solver.alg.newton.NewtonStepSolver`); return a :class:`SolveResult`.

        Raises :class:`ConvergenceError` (with the result attached) when the
        tolerance is not met within ``max_iterations`` and
        ``settings.raise_on_failure`` is true.
        """
        return self.step_solver.solve()

    def _multipliers_at_points(self, to_points):
        """Hold sigma' and gamma by their values at the points (``True``) or by their DG1 dofs (``False``)."""
        convert = self.dg1.point_values if to_points else self.dg1.vertex_values
        for function in (self.sigma_dev, self.gamma):
            function.x.array[:] = convert(function.x.array.reshape(-1, 3)).ravel()

    @property
    def acceleration_tolerance(self):
        """The bound (m/s^2) of the residual forces per unit mass (:mod:`solver.alg.residuals`):
        ``residual_tol`` times ``g`` (``U^2 / L`` without gravity)."""
        return self.settings.residual_tol * self.acceleration_scale

    @property
    def velocity_tolerance(self):
        """The bound (m/s) of the compatibility gaps (:mod:`solver.alg.residuals`): ``residual_tol * U``."""
        return self.settings.residual_tol * self.velocity_scale

    def tolerance_description(self):
        """The stopping rule's tolerance in words, for messages: ``residual_tol = ...: ... m/s^2`` or
        ``increment_tol = ...``."""
        s = self.settings
        if s.stopping == "increments":
            return f"increment_tol = {s.increment_tol:g}"
        return f"residual_tol = {s.residual_tol:g}: {self.acceleration_tolerance:.3g} m/s^2"

    def _free_velocity_mass(self):
        """The W indices of the velocity dofs without a Dirichlet constraint, and ``rho M_ii`` of each (kg/m)."""
        bcs = self.constraints.bcs
        constrained = np.concatenate([bc.dof_indices()[0] for bc in bcs]) if bcs else np.zeros(0, dtype=np.int32)
        free = ~np.isin(self._V2W, constrained)
        return self._V2W[free], self.density * np.repeat(self._velocity_mass, 2)[free]

    # -------------------------------------------------------------- the steps
    # ------------------------------------------------------------------ state
    @property
    def has_iterated(self):
        """Whether the iteration has run on this problem (its relaxations and multiplier vector exist)."""
        return self._p_relaxed is not None

    def state(self):
        """Copies of every array the next :meth:`solve` starts from.

        With :meth:`restore` this retries a step from where it began (a cut
        time step) or continues a run from a checkpoint on the same mesh.
        """
        return dict(
            functions={name: getattr(self, name).x.array.copy() for name in _STATE_FUNCTIONS},
            solution=self.x.array.copy(),
            relaxed_pressure=None if self._p_relaxed is None else self._p_relaxed.copy(),
            coulomb={part.tag: part.saved() for part in self.coulomb_parts})

    #: Entries of :meth:`state` that are None until the first iteration.
    OPTIONAL_STATE = ("relaxed_pressure",)

    def state_template(self):
        """A :meth:`state` of this problem with every optional part present (the relaxed pressure), to check
        a saved state's shapes against (a checkpoint's): a saved state may have None for an entry of
        :data:`OPTIONAL_STATE`."""
        template = self.state()
        template["relaxed_pressure"] = template["functions"]["_p_nodes"]
        return template

    def restore(self, state):
        """Set the state saved by :meth:`state` (of this problem, or of one on an identical mesh)."""
        for name, values in state["functions"].items():
            getattr(self, name).x.array[:] = values
        self.x.array[:] = state["solution"]
        self._p_relaxed = None if state["relaxed_pressure"] is None else state["relaxed_pressure"].copy()
        for tag, saved in state["coulomb"].items():
            self._coulomb_part(tag).restore(saved)

    def _coulomb_part(self, tag):
        for part in self.coulomb_parts:
            if part.tag == tag:
                return part
        raise ParameterError("tag", tag, "is not a CoulombFriction boundary part")

    # ----------------------------------------------------------------- output
    def coulomb_state(self):
        """``{tag: CoulombState}`` of the Coulomb parts: normal axis, node coordinates (n, 2),
        ``sigma_n``, ``sigma_T`` (Pa), ``delta`` and ``u_T`` (m/s) at the part's P2 nodes."""
        xy = self.V.tabulate_dof_coordinates()[:, :2]
        return {part.tag: part.nodal_state(xy, self.u.x.array) for part in self.coulomb_parts}

    def set_coulomb_state(self, tag, sigma_T, delta):
        """Set the tangential stress sigma_T (Pa) and slip multiplier delta (m/s) of a Coulomb part."""
        self._coulomb_part(tag).set_state(sigma_T, delta)

    def assembled_rhs(self):
        """The right-hand side of (31) assembled from its UFL form (reference for the matrix version)."""
        return self.forms.assembled_rhs()

    def point_state(self):
        """``(D, sigma', p)`` at the points of the local step (:class:`~solver.alg.forms.DG1Projection`): the
        deviator of D(u) and sigma' (n, 3), the pressure (n,)."""
        return (self._D_nodes.x.array.reshape(-1, 3).copy(),
                self.dg1.point_values(self.sigma_dev.x.array.reshape(-1, 3)), self.dg1.pressure(self.p.x.array))

    def nodal_fields(self):
        """Fields at the points of the local step (:class:`~solver.alg.forms.DG1Projection`, one per DG1
        dof): coordinates ``x`` (n, 2), ``D`` and ``sigma_dev`` (n, 3), ``pressure`` (n,) and the derived
        fields of :meth:`Rheology.derived_fields` (where the yield condition is imposed)."""
        D, sigma, p = self.point_state()
        xy = self.Qs.tabulate_dof_coordinates()[:, :2]
        x = np.column_stack([self.dg1.point_values(xy[:, 0]), self.dg1.point_values(xy[:, 1])])
        out = dict(x=x, D=D, pressure=p, sigma_dev=sigma)
        out.update(self.rheology.derived_fields(D, p, sigma))
        return out

    @property
    def x(self):
        """The PETSc solution vector of step 1 (the mixed ``(u, p)`` dofs of W)."""
        return self.operator.x

    @property
    def linear_algebra(self):
        """Counts and total wall times (s) of the linear algebra, for the cost floor (assignable): the ALG's
        step-1 factorisations and back-substitutions and the Newton solver's, added."""
        counts = dict(self.operator.linear_algebra)
        for key, value in self.step_solver.linear_algebra.items():
            counts[key] += value
        return counts

    @linear_algebra.setter
    def linear_algebra(self, counts):
        self.operator.linear_algebra = dict(counts)
        own = self.step_solver.linear_algebra     # the ALG's is empty: its costs are the operator's
        for key in own:
            own[key] = 0

    @property
    def pressure_is_determined(self):
        """False when every exterior facet is constrained (the pressure is then fixed by a zero mean)."""
        return self.constraints.pressure_is_determined

    @property
    def num_dofs(self):
        return self.W.dofmap.index_map.size_local * self.W.dofmap.index_map_bs

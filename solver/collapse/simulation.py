"""Granular column collapse in time: the moving material domain, the lifted gate, diagnostics.

Each time step ``k`` (backward Euler, eqs. 26-30):

1. the gate's lower edge is at ``y_b = V_b t^k``: the column face above it
   is a frictionless no-penetration boundary, below it the face is free;
2. the ALG iteration (:mod:`solver.viscoplastic`) gives ``u^k`` on the
   current domain, warm-started from the previous step;
3. the mesh moves with the material, ``x^k = x^{k-1} + dt u^k`` at the
   vertices (Lagrangian frame, so the convective term of (26) vanishes
   from the step-1 operator); nodes pushed through the bed or the upper
   wall are put back on it;
4. when the worst triangle degrades below ``remesh_quality``, or every
   ``remesh_every`` steps, the domain is remeshed with gmsh (size field of
   Section 3) and every state field is transferred.

The run ends when the whole mass is at rest (max |u| below ``rest_speed``
after the flow has started) or at ``t_max``.

Recovery (documented remedies, each counted in the run's metrics):

- the ALG iteration does not meet its tolerance within ``max_iterations``,
  or the velocity or pressure is not finite: the step is retried from the
  state it started from, first on a fresh mesh with the normal stress of
  the Coulomb threshold relaxed (:data:`RETRY_NORMAL_STRESS_RELAXATION`:
  under a high mu_b the iteration can cycle between two states at a front
  node that sticks and slips in turn, and the relaxation damps the cycle;
  the converged step is a solution of the same discrete problem), then as
  two steps of dt/2 (inertia rho/dt makes the step-1 operator better
  conditioned), at most :data:`MAX_STEP_CUTS` times (dt/8) before the run
  stops; the next step is solved with the paper's scheme again;
- triangles invert within one step even on a fresh mesh, or the free
  surface crosses itself (a thin tongue slides over another part of the
  domain: every triangle keeps its orientation, the mesh overlaps itself):
  the mesh is moved by dt/2, remeshed, and moved by the remaining dt/2
  with the transferred velocity (the Lagrangian update of each material
  point is unchanged), at most :data:`MAX_MOVE_SPLITS` times;
- this persists however short the move, and the inverting triangle has
  its three vertices on the free surface or at its ends (or the crossing
  segments are there): the boundary folds onto itself below the mesh size
  (a tongue rolling over a front stuck on the bed).  The fold is cut: the
  free-surface vertices of the fold, or the chain between two of them,
  whose removal changes the area least are left out of the boundary (the
  new boundary must stay simple before and after the move), and the
  domain is remeshed; at most :data:`MAX_FOLD_CUTS` cuts per move.  The
  area cut off or filled in shows in the mass balance (``fold_cut_area``);
- the front reaches the end of the bed: no remedy (``bed_length`` is a
  setting); the run stops.

A run that stops raises :class:`SimulationError` naming scenario, step,
time and cause; :meth:`CollapseSimulation.partial_result` keeps what it
produced.  With ``checkpoint_path`` the run writes its whole state there
every ``checkpoint_interval`` seconds of wall time (atomically);
:meth:`CollapseSimulation.from_checkpoint` continues it, step for step as
the uninterrupted run.
"""
from __future__ import annotations

import dataclasses
import math
import os
import pickle
import time
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from solver.mesh import geometry

from solver.mesh import motion

from solver.mesh import generation, transfer
from solver.collapse.diagnostics import deposit_metrics, surface_profile
from solver.fields import CELL_FIELDS, RUN_EVENTS, TIME_SERIES
from solver.physics.boundary import FrictionlessSlip
from solver.atomic import atomic_output
from solver.errors import ConvergenceError, ParameterError
from solver.mesh.tags import BED, FREE_SURFACE, GATE, WALL
from solver.physics.parameters import gravity_vector
from solver.collapse.scenario import Scenario
from solver.alg.problem import ViscoplasticProblem

#: Recovery limits: time-step halvings of one step, and move splittings of one move.
MAX_STEP_CUTS = 3
MAX_MOVE_SPLITS = 3
#: omega_n of the Coulomb normal stress in the retries of a failed step (1 is the paper's scheme).
RETRY_NORMAL_STRESS_RELAXATION = 0.3
#: Boundary folds cut in one mesh move at the shortest split (see :meth:`CollapseSimulation._cut_fold`).
MAX_FOLD_CUTS = 3
#: Format of the checkpoint files written by :meth:`CollapseSimulation.write_checkpoint`.
CHECKPOINT_VERSION = 2


class SimulationError(RuntimeError):
    """A collapse run cannot go on; the message names scenario, step, time and cause."""


class CheckpointError(ParameterError):
    """A checkpoint file cannot continue this run (unreadable, another version, another scenario)."""


class _StepFailure(Exception):
    """The solve of one (sub)step failed; the step can be retried from its initial state."""


@dataclass
class Snapshot:
    """State at one time on the mesh of that time.

    Only what lives on the P1 mesh is stored as such: P1 values at vertices
    (:data:`~solver.fields.NODE_FIELDS`; the P2 velocity is sampled at the
    vertices) and cell means of the DG1 fields
    (:data:`~solver.fields.CELL_FIELDS`).
    """

    time: float
    vertices: np.ndarray                 # (N, 2) m
    triangles: np.ndarray                # (M, 3)
    node_fields: Dict[str, np.ndarray]   # NODE_FIELDS names -> (N,)
    cell_fields: Dict[str, np.ndarray]   # CELL_FIELDS names -> (M,)
    boundary_edges: np.ndarray           # (K, 2) vertex pairs
    boundary_kinds: np.ndarray           # (K,) BED, WALL, GATE or FREE_SURFACE
    surface_x: np.ndarray                # m
    surface_h: np.ndarray                # m, free-surface height h(x)


@dataclass
class CollapseResult:
    scenario: Scenario
    time_series: Dict[str, np.ndarray]
    snapshots: List[Snapshot]
    metrics: Dict[str, float]
    stop_reason: str = ""
    initial_area: float = float("nan")   # m2


def initial_column_mesh(scenario: Scenario, polygon=None, msh_path=None):
    """Mesh of the column ``[0, r0] x [0, h0]`` (or ``polygon = (points, kinds)``, counter-clockwise,
    kinds as in :func:`solver.remesh.mesh_polygon`) with the size field of a lithostatic pressure.

    Returns ``(mesh, facet_tags)``; ``msh_path`` also writes it as a gmsh file.
    """
    return generation.mesh_from_source(initial_column_source(scenario, polygon, msh_path))


def initial_column_source(scenario: Scenario, polygon=None, msh_path=None):
    """The :class:`~solver.remesh.MeshSource` of :func:`initial_column_mesh`."""
    s = scenario
    if polygon is None:
        points = np.array([[0.0, 0.0], [s.r0, 0.0], [s.r0, s.h0], [0.0, s.h0]])
        kinds = np.array([BED, GATE if s.gate else FREE_SURFACE, FREE_SURFACE, WALL])
    else:
        points, kinds = np.asarray(polygon[0], dtype=float), np.asarray(polygon[1])
    top = points[:, 1].max()
    cos = math.cos(math.radians(s.theta))
    size = generation.SizeField.from_fields(
        pressure=lambda p: s.rho * s.g * cos * np.clip(top - p[:, 1], 0, None),
        speed=lambda p: np.zeros(len(p)), h_min=s.h_min, h_max=s.h_max,
        p_ref=s.pressure_scale, u_ref=s.size_speed,
        bounds=(points.min(axis=0), points.max(axis=0)), spacing=s.h_min / 2)
    return generation.polygon_source(points, kinds, size, msh_path=msh_path)


class CollapseSimulation:
    """One collapse run of a :class:`~solver.scenario.Scenario`.

    ``run()`` steps to the end and returns a :class:`CollapseResult`;
    ``step()`` advances one time step (for users who drive the loop).
    The initial domain is the scenario's column, ``initial_polygon``, or a
    ready ``initial_mesh``: a :class:`~solver.remesh.MeshSource` (e.g. from
    :func:`solver.remesh.read_mesh_source`) or ``(mesh, facet_tags)``, tagged
    as :func:`initial_column_mesh` does.  ``checkpoint_path``: see the module
    docstring (checkpoints need a mesh source: from the first remesh on if
    the initial mesh is given as ``(mesh, facet_tags)``).
    """

    def __init__(self, scenario: Scenario, progress: Optional[Callable[[dict], None]] = None,
                 initial_polygon=None, initial_mesh=None, checkpoint_path=None, checkpoint_interval=300.0):
        self._start(scenario, progress, checkpoint_path, checkpoint_interval)
        if initial_mesh is None:
            initial_mesh = initial_column_source(scenario, initial_polygon)
        if isinstance(initial_mesh, generation.MeshSource):
            self._setup(*generation.mesh_from_source(initial_mesh), source=initial_mesh)
        else:
            self._setup(*initial_mesh)
        self.area0 = self.area()
        self.potential_energy0 = self.potential_energy()

    def _start(self, scenario, progress, checkpoint_path, checkpoint_interval):
        """The state of a run before its first step (no mesh yet)."""
        self.scenario = s = scenario
        self.progress = progress
        self.gravity = gravity_vector(s.theta, s.g)
        self.t, self.k = 0.0, 0
        self.series = {name: [] for name in TIME_SERIES}
        self.snapshots: List[Snapshot] = []
        self._pending_snapshots = list(s.snapshot_times)
        self.remesh_count = 0
        self.touchdowns = 0
        self.closed_notches = 0
        self.final_snapshot: Optional[Snapshot] = None
        self.total_iterations = 0
        self.time_step_cuts = 0
        self.split_moves = 0
        self.relaxed_retries = 0
        self._normal_stress_relaxation = 1.0
        self.fold_cuts = 0
        self.fold_cut_area = 0.0
        self.restarts = 0
        self._flow_started = False
        self._wall0 = time.perf_counter()
        self._linear_algebra = {}
        self.checkpoint_path, self.checkpoint_interval = checkpoint_path, checkpoint_interval
        self._last_checkpoint = self._wall0
        self._step_dt = s.dt
        self._step_multiple = 1     # the last step was _step_multiple x dt

    # ----------------------------------------------------------------- meshes
    def _conditions(self, tags, t):
        """The boundary conditions of a problem built at time ``t`` (the gate while it is down)."""
        s = self.scenario
        present = set(np.unique(tags.values).tolist())
        conditions = {BED: s.bed_condition(), WALL: s.wall_condition()}
        if self._gate_active(t + s.dt) and GATE in present:
            conditions[GATE] = FrictionlessSlip()
        return {tag: c for tag, c in conditions.items() if tag in present}

    def _setup(self, mesh, tags, previous=None, source=None):
        """Build the problem on a (new) mesh; transfer the state from ``previous`` if given.

        ``source`` (the mesh's :class:`~solver.remesh.MeshSource`) and the
        set-up time are kept for checkpoints: the same problem is rebuilt from them.
        """
        s = self.scenario
        self.mesh, self.tags = mesh, tags
        self._mesh_source, self._setup_time = source, self.t
        self.problem = ViscoplasticProblem(
            mesh, tags, s.rheology, self._conditions(tags, self.t), density=s.rho, gravity=self.gravity,
            dt=self._step_dt,
            settings=dataclasses.replace(s.algorithm, normal_stress_relaxation=self._normal_stress_relaxation,
                                         velocity_scale=math.sqrt(s.g * s.h0),
                                         strain_rate_scale=math.sqrt(s.g / s.h0),
                                         stress_scale=s.rho * s.g * s.h0))
        P1v = fem.VectorFunctionSpace(mesh, ("Lagrange", 1))
        self.material_coordinates = fem.Function(P1v, name="material_coordinates")
        self._node_to_V = geometry.vertex_dofs(mesh, self.problem.V)
        self._node_to_P = geometry.vertex_dofs(mesh, self.problem.P)
        self._node_to_X = geometry.vertex_dofs(mesh, P1v)
        self._gate_facets_now = np.zeros(0, np.int32)
        self._operator_stale = False
        rho = fem.Constant(mesh, PETSc.ScalarType(s.rho))
        self._kinetic_energy = fem.form(0.5 * rho * ufl.inner(self.problem.u, self.problem.u) * ufl.dx)
        # E_p = -int rho f.x dx (J/m): the body force f is constant in slope coordinates
        self._potential_energy = fem.form(
            -rho * ufl.dot(fem.Constant(mesh, PETSc.ScalarType(tuple(self.gravity))), ufl.SpatialCoordinate(mesh))
            * ufl.dx)
        self._boundary_motion = motion.BoundaryMotion(
            geometry.boundary_loop(mesh), mesh.geometry.x[:, :2], self.problem.V.tabulate_dof_coordinates()[:, :2],
            tolerance=self.boundary_tolerance)
        if previous is None:
            self.material_coordinates.interpolate(lambda x: x[:2])
        else:
            self._transfer_state(previous)
            self._add_linear_algebra(previous[0])
            previous[0].destroy()

    def _transfer_state(self, previous):
        old_problem, old_X, old_mesh = previous
        locator = transfer.PointLocator(old_mesh)
        p = self.problem
        transfer.transfer(old_problem.u, p.u, locator)
        p.set_previous_velocity(p.u)
        transfer.transfer(old_problem.sigma_dev, p.sigma_dev, locator)
        transfer.transfer(old_problem.gamma, p.gamma, locator)
        transfer.transfer(old_X, self.material_coordinates, locator)
        old_parts = old_problem.coulomb_state()
        for tag, new in p.coulomb_state().items():
            if tag not in old_parts:
                continue
            old = old_parts[tag]
            along = 1 - new.normal_axis
            order = np.argsort(old.xy[:, along])
            coordinate = old.xy[order, along]
            p.set_coulomb_state(tag, np.interp(new.xy[:, along], coordinate, old.sigma_T[order]),
                                np.interp(new.xy[:, along], coordinate, old.delta[order]))

    def _add_linear_algebra(self, problem):
        for key, value in problem.linear_algebra.items():
            self._linear_algebra[key] = self._linear_algebra.get(key, 0) + value

    def linear_algebra_costs(self):
        """Mean factorisation and back-substitution times (s) over the run, and the cost-floor ratio
        wall / (steps x (factorisation + back-substitution)): 1 would be one linear solve per step."""
        totals = dict(self._linear_algebra)
        for key, value in self.problem.linear_algebra.items():
            totals[key] = totals.get(key, 0) + value
        factorisation = totals["factorisation_seconds"] / max(totals["factorisations"], 1)
        back_substitution = totals["back_substitution_seconds"] / max(totals["back_substitutions"], 1)
        wall = time.perf_counter() - self._wall0
        floor = max(self.k, 1) * (factorisation + back_substitution)
        return dict(factorisation_time=factorisation, back_substitution_time=back_substitution,
                    cost_floor_ratio=wall / floor if floor > 0 else float("nan"))

    def remesh(self, moved=None, drop=()):
        """Remesh the current domain with the adaptive size field and transfer every state field.

        ``moved`` (vertex positions after a step) remeshes the moved domain
        instead, with the fields taken from the current mesh at the new
        points (used when the move flattens triangles: see :meth:`_move_mesh`).
        ``drop``: boundary nodes left out of the new boundary (:meth:`_cut_fold`).
        """
        s = self.scenario
        mesh = self.mesh
        # the topology has not changed since set-up: the loop is still valid
        loop = self._boundary_motion.loop
        loop = loop[~np.isin(loop, np.asarray(drop, dtype=loop.dtype))]
        points = (mesh.geometry.x[loop, :2] if moved is None else moved[loop]).copy()
        locator = transfer.PointLocator(mesh)
        speed_of = lambda pts: np.linalg.norm(locator.evaluate(self.problem.u, pts), axis=1)  # noqa: E731
        pressure_of = lambda pts: locator.evaluate(self.problem.p, pts)[:, 0]  # noqa: E731
        lo, hi = points.min(axis=0), points.max(axis=0)
        size = generation.SizeField.from_fields(pressure_of, speed_of, s.h_min, s.h_max, s.pressure_scale,
                                            s.size_speed, (lo, hi), s.h_min / 2)
        kinds = self._segment_kinds(points)
        points, kinds = self._close_notches(points, kinds)
        # straight parts keep their end points only; gmsh subdivides them
        # with the size field; the free surface keeps its vertices, thinned
        points, kinds = self._simplify_boundary(points, kinds, size)
        try:
            source = generation.polygon_source(points, kinds, size, label=f"scenario '{s.name}', step {self.k}, "
                                                                       f"t = {self.t:.4f} s, remesh")
        except ValueError as err:
            self._fail(f"remeshing is impossible: {err}")
        previous = (self.problem, self.material_coordinates, mesh)
        self._setup(*generation.mesh_from_source(source), previous, source=source)
        self.remesh_count += 1

    @property
    def boundary_tolerance(self):
        """Distance (m) within which a node counts as on the bed, the wall or the gate plane."""
        return 1e-7 * self.scenario.h0

    def _segment_kinds(self, points):
        s = self.scenario
        eps = self.boundary_tolerance
        nxt = np.roll(points, -1, axis=0)
        kinds = np.full(len(points), FREE_SURFACE)
        kinds[(points[:, 1] <= eps) & (nxt[:, 1] <= eps)] = BED
        kinds[(points[:, 0] <= eps) & (nxt[:, 0] <= eps)] = WALL
        if self._gate_active(self.t + s.dt):
            y_gate = self._gate_height(self.t + s.dt)
            on_gate = (np.abs(points[:, 0] - s.r0) <= eps) & (np.abs(nxt[:, 0] - s.r0) <= eps)
            kinds[on_gate & (np.minimum(points[:, 1], nxt[:, 1]) >= y_gate - eps)] = GATE
        return kinds

    def _close_notches(self, points, kinds):
        """Drop free-surface vertices that have landed on the bed or the wall inside the free surface.

        Such a vertex is the tip of an air notch under an overhang (a front
        rolling over an adhering bed); keeping it would pinch a piece of the
        mass off.  Dropping it fills the notch; the area added shows in the
        mass balance.
        """
        eps = self.boundary_tolerance
        inside_free = (kinds == FREE_SURFACE) & (np.roll(kinds, 1) == FREE_SURFACE)
        drop = inside_free & ((points[:, 1] <= eps) | (points[:, 0] <= eps))
        self.closed_notches += int(drop.sum())
        return points[~drop], kinds[~drop]

    def _simplify_boundary(self, points, kinds, size):
        n = len(points)
        # rotate so that the loop starts at a change of kind
        changes = np.flatnonzero(kinds != np.roll(kinds, 1))
        start = changes[0] if len(changes) else 0
        points, kinds = np.roll(points, -start, axis=0), np.roll(kinds, -start)
        out_points, out_kinds = [], []
        i = 0
        while i < n:
            j = i
            while j + 1 < n and kinds[j + 1] == kinds[i]:
                j += 1
            run = np.vstack([points[i:j + 1], points[(j + 1) % n]])
            if kinds[i] == FREE_SURFACE:
                run = generation.coarsen_polyline(run, size)
            else:
                run = run[[0, -1]]
            out_points.extend(run[:-1])
            out_kinds.extend([kinds[i]] * (len(run) - 1))
            i = j + 1
        return np.array(out_points), np.array(out_kinds)

    # ------------------------------------------------------------------- gate
    def _gate_active(self, t):
        s = self.scenario
        return s.gate and t < s.gate_lift_time

    def _gate_height(self, t):
        return self.scenario.gate_speed * t

    def _gate_facets(self, t):
        s = self.scenario
        eps = self.boundary_tolerance
        facets = geometry.exterior_facets(self.mesh)
        ends = self.mesh.geometry.x[geometry.facet_nodes(self.mesh, facets), :2]
        on_plane = np.all(np.abs(ends[:, :, 0] - s.r0) <= eps, axis=1)
        covered = ends[:, :, 1].min(axis=1) >= self._gate_height(t) - eps
        return facets[on_plane & covered].astype(np.int32)

    # ------------------------------------------------------------ diagnostics
    def area(self):
        return float(np.abs(geometry.signed_areas(self.mesh)).sum())

    def potential_energy(self):
        """E_p = -int_Omega rho f.x dx (J per metre of channel width), f the gravity in slope coordinates."""
        return float(fem.assemble_scalar(self._potential_energy))

    def vertex_velocity(self):
        return self.problem.u.x.array.reshape(-1, 2)[self._node_to_V]

    def _record(self, result, remeshed, dt):
        x = self.mesh.geometry.x
        on_wall = x[:, 0] <= self.boundary_tolerance
        u = self.problem.u.x.array.reshape(-1, 2)
        values = dict(
            time=self.t, dt=dt, iterations=result.iterations,
            residual_strain_rate=result.final_residuals["strain_rate"],
            residual_stress=result.final_residuals["stress"],
            residual_velocity=result.final_residuals["velocity"],
            residual_slip=result.final_residuals["slip"],
            front_position=float(x[:, 0].max()),
            wall_thickness=float(x[on_wall, 1].max()) if on_wall.any() else 0.0,
            kinetic_energy=float(fem.assemble_scalar(self._kinetic_energy)),
            potential_energy_released=self.potential_energy0 - self.potential_energy(),
            max_speed=float(np.linalg.norm(u, axis=1).max()),
            area=self.area(), gate_height=min(self._gate_height(self.t), self.scenario.h0)
            if self.scenario.gate else 0.0,
            remeshed=int(remeshed), wall_time=time.perf_counter() - self._wall0)
        for name, value in values.items():
            self.series[name].append(value)
        return values

    def snapshot(self):
        """The current state as a :class:`Snapshot` (vertex values and cell means)."""
        p = self.problem
        u = self.vertex_velocity()
        fields = p.nodal_fields()
        cells = p.Qs.dofmap.list.array.reshape(-1, 3)
        X = self.material_coordinates.x.array.reshape(-1, 2)[self._node_to_X]
        loop = self._boundary_motion.loop
        x = self.mesh.geometry.x[:, :2]
        x_grid = np.linspace(0.0, self.scenario.bed_length, 801)
        return Snapshot(
            time=self.t, vertices=x.copy(), triangles=geometry.cell_nodes(self.mesh).copy(),
            node_fields=dict(velocity_x=u[:, 0].copy(), velocity_y=u[:, 1].copy(),
                             speed=np.linalg.norm(u, axis=1), pressure=p.p.x.array[self._node_to_P].copy(),
                             material_x=X[:, 0].copy(), material_y=X[:, 1].copy()),
            cell_fields={name: fields[name][cells].mean(axis=1) for name in CELL_FIELDS},
            boundary_edges=np.column_stack([loop, np.roll(loop, -1)]),
            boundary_kinds=self._segment_kinds(x[loop]),
            surface_x=x_grid, surface_h=surface_profile(self.mesh, x_grid))

    # ------------------------------------------------------------------ steps
    def _fail(self, cause):
        raise SimulationError(f"scenario '{self.scenario.name}', step {self.k}, t = {self.t:.4f} s: {cause}")

    def step(self):
        """Advance one time step (as sub-steps if a remedy cut it); returns the diagnostics of its last part."""
        s = self.scenario
        self.k += 1
        n = int(round(self.t / s.dt))       # the time grid of dt
        self._step_multiple = self._next_step_multiple(n)
        t_end = (n + self._step_multiple) * s.dt
        try:
            return self._advance(t_end, self._step_multiple * s.dt, MAX_STEP_CUTS, t_end)
        finally:
            self._set_normal_stress_relaxation(1.0)

    def _set_normal_stress_relaxation(self, omega):
        """omega_n of the current problem and of those remeshing builds (see :data:`RETRY_NORMAL_STRESS_RELAXATION`)."""
        self._normal_stress_relaxation = omega
        self.problem.settings = dataclasses.replace(self.problem.settings, normal_stress_relaxation=omega)

    def _next_step_multiple(self, n):
        """m of the next step m dt: 1 for a fixed dt; else the largest power of two with m dt <= dt_max,
        m dt U <= courant h_min, m at most twice the last one and the step ending by t_max."""
        s = self.scenario
        if s.dt_control == "fixed":
            return 1
        speed = self.series["max_speed"][-1] if self.series["max_speed"] else 0.0
        if self._gate_active(self.t + s.dt):
            speed = max(speed, s.gate_speed)
        limit = min(s.dt_max, s.courant * s.h_min / speed if speed > 0 else s.dt_max,
                    2 * self._step_multiple * s.dt)
        remaining = max(1, int(round(s.t_max / s.dt)) - n)
        m = 1
        while 2 * m * s.dt <= limit * (1 + 1e-12) and 2 * m <= remaining:
            m *= 2
        return m

    def _advance(self, t_end, dt, cuts_left, step_end):
        """Advance from ``t_end - dt`` to ``t_end``; on a failed solve, retry on a fresh mesh with the normal
        stress relaxed, then as two steps of dt/2."""
        saved = self.problem.state()
        try:
            return self._substep(t_end, dt, step_end)
        except _StepFailure as failure:
            if cuts_left == 0:
                self._fail(f"{failure}, after a relaxed retry on a fresh mesh and cutting the time step "
                           f"{MAX_STEP_CUTS} times to dt = {dt:g} s")
            self.problem.restore(saved)
            if self._normal_stress_relaxation == 1.0:
                self.relaxed_retries += 1
                self._set_normal_stress_relaxation(RETRY_NORMAL_STRESS_RELAXATION)
                self.remesh()
                return self._advance(t_end, dt, cuts_left, step_end)
            self.time_step_cuts += 1
            self._advance(t_end - dt / 2, dt / 2, cuts_left - 1, step_end)
            return self._advance(t_end, dt / 2, cuts_left - 1, step_end)

    def _substep(self, t_end, dt, step_end):
        s = self.scenario
        p = self.problem
        if GATE in p.boundary_conditions:
            self._gate_facets_now = (self._gate_facets(t_end) if self._gate_active(t_end)
                                     else np.zeros(0, np.int32))
            p.set_part_facets(GATE, self._gate_facets_now, refactorise=False)
            self._operator_stale = True
        if p.dt != dt:
            p.set_time_step(dt, refactorise=False)
            self._operator_stale = True
        self._step_dt = dt
        if self._operator_stale:
            # a new problem (after remeshing) is assembled already
            p.update_geometry()
            self._operator_stale = False
        try:
            result = p.solve()
        except ConvergenceError as err:
            self.total_iterations += err.result.iterations
            raise _StepFailure(f"the augmented Lagrangian iteration did not converge ({err})") from None
        if not np.all(np.isfinite(p.u.x.array)) or not np.all(np.isfinite(p.p.x.array)):
            self.total_iterations += result.iterations
            raise _StepFailure("NaN or inf in the velocity or pressure")
        self.t = t_end
        self.total_iterations += result.iterations
        p.accept_step()
        self._take_due_snapshots()
        if abs(t_end - step_end) < 1e-9 * s.dt and self._is_last_step():
            # the final state, before the mesh moves (a remesh would leave
            # the derived fields of the new problem unsolved)
            self.final_snapshot = self.snapshot()
        remeshed = self._move_mesh(dt)
        values = self._record(result, remeshed, dt)
        if values["front_position"] >= s.bed_length - s.h_min:
            self._fail(f"the front (x_f = {values['front_position']:.4f} m) reached the end of the bed "
                       f"(bed_length = {s.bed_length} m); lengthen the bed")
        if values["max_speed"] > 10 * s.rest_speed:
            self._flow_started = True
        if self.progress:
            self.progress(values)
        return values

    def _take_due_snapshots(self):
        while self._pending_snapshots and self.t >= self._pending_snapshots[0] - 0.5 * self.scenario.dt:
            self._pending_snapshots.pop(0)
            self.snapshots.append(self.snapshot())

    def _moved_positions(self, dt):
        """Vertex positions after one step: Lagrangian, with the area-consistent boundary correction."""
        x = self.mesh.geometry.x[:, :2]
        u = self.vertex_velocity()
        on_gate = np.zeros(len(x), dtype=bool)
        on_gate[geometry.facet_nodes(self.mesh, self._gate_facets_now).ravel()] = True
        x_new = x + dt * u + self._boundary_motion.correction(
            x, u, self.problem.u.x.array.reshape(-1, 2), dt, fixed_x=on_gate)
        # material cannot cross the bed or the upper wall
        x_new[:, 1] = np.maximum(x_new[:, 1], 0.0)
        x_new[:, 0] = np.maximum(x_new[:, 0], 0.0)
        return x_new

    def _move_mesh(self, dt, splits_left=None, cuts_left=None):
        """Move the mesh with the material; remesh on degraded quality or on cadence."""
        s = self.scenario
        splits_left = MAX_MOVE_SPLITS if splits_left is None else splits_left
        cuts_left = MAX_FOLD_CUTS if cuts_left is None else cuts_left
        x_new, quality, crossings = self._trial_move(dt)
        if quality.min() <= 0.0 or len(crossings):
            # remesh the current (valid) domain, then move the new mesh
            self.remesh()
            x_new, quality, crossings = self._trial_move(dt)
            if quality.min() <= 0.0 or len(crossings):
                if not len(crossings) and self._is_touchdown(x_new, quality):
                    # free-surface material lands on the bed (or the wall) and
                    # flattens the triangles under it: remesh the moved domain,
                    # whose boundary runs straight along the bed (see
                    # _close_notches); the fields come from the valid mesh before
                    # the move (a flattened cell cannot be evaluated)
                    self.remesh(moved=x_new)
                    self.touchdowns += 1
                    return True
                if splits_left == 0:
                    if cuts_left > 0 and self._cut_fold(x_new, quality, crossings):
                        return self._move_mesh(dt, 0, cuts_left - 1)
                    defects = ([f"{np.sum(quality <= 0)} triangles invert"] if quality.min() <= 0.0 else []) + (
                        [f"the free surface crosses itself ({len(crossings)} pairs of segments)"]
                        if len(crossings) else [])
                    self._fail(" and ".join(defects) + f" within one move of dt = {dt:g} s even on a fresh mesh, "
                               f"after splitting the move {MAX_MOVE_SPLITS} times"
                               + (f" and cutting {MAX_FOLD_CUTS} boundary folds" if cuts_left == 0 else
                                  " (not a fold of the free surface that can be cut)"))
                # move half-way, remesh there, and move on with the transferred velocity
                self.split_moves += 1
                self._move_mesh(dt / 2, splits_left - 1, cuts_left)
                self.remesh()
                self._move_mesh(dt / 2, splits_left - 1, cuts_left)
                return True
            self.mesh.geometry.x[:, :2] = x_new
            self._operator_stale = True
            return True
        self.mesh.geometry.x[:, :2] = x_new
        self._operator_stale = True
        if quality.min() < s.remesh_quality or (s.remesh_every and self.k % s.remesh_every == 0):
            self.remesh()
            return True
        return False

    def _trial_move(self, dt):
        """The vertex positions after a move of ``dt``, the triangle qualities there, and the pairs of
        free-surface segments (loop positions) that meet there.

        The triangles can all keep their orientation while a thin tongue
        slides over another part of the domain: the mesh then overlaps
        itself, which only the boundary shows.
        """
        x_new = self._moved_positions(dt)
        loop = self._boundary_motion.loop
        kinds = self._segment_kinds(self.mesh.geometry.x[loop, :2])
        return (x_new, geometry.shape_quality(self.mesh, x_new),
                geometry.crossing_segments(x_new[loop], among=kinds == FREE_SURFACE))

    def _cut_fold(self, x_new, quality, crossings):
        """Cut the boundary fold that an inverting triangle, or two crossing segments, span (see the module
        docstring); False if there is none to cut.

        The corners of the fold are the vertices of the first inverted cell
        if they are all on the boundary, else the ends of the first pair of
        crossing segments.  Candidates: leave out one corner, or the chain of
        boundary vertices between two corners (the shorter way round); only
        free-surface vertices between free-surface segments are left out,
        so the bed, the wall and the gate keep their ends.  The candidate
        whose boundary is simple now and after the move and changes the
        area least is remeshed.
        """
        loop = self._boundary_motion.loop
        n = len(loop)
        position = {int(node): i for i, node in enumerate(loop)}
        bad = geometry.cell_nodes(self.mesh)[quality <= 0.0]
        corners = [position.get(int(v)) for v in bad[0]] if len(bad) else [None]
        if None in corners:
            if not len(crossings):
                return False
            i, j = crossings[0]
            corners = [i, (i + 1) % n, j, (j + 1) % n]
        x = self.mesh.geometry.x[:, :2]
        kinds = self._segment_kinds(x[loop])
        free = kinds == FREE_SURFACE
        free_vertex = free & np.roll(free, 1)
        candidates = {frozenset([i]) for i in corners}
        for a in corners:
            for b in corners:
                gap = (b - a) % n
                if a != b and 1 < gap <= n // 2:
                    candidates.add(frozenset((a + j) % n for j in range(1, gap)))
        area = geometry.polygon_area(x[loop])
        best = None
        for chain in candidates:
            if not all(free_vertex[i] for i in chain):
                continue
            kept = np.setdiff1d(np.arange(n), sorted(chain))
            keep = loop[kept]
            if (len(geometry.crossing_segments(x[keep]))
                    or len(geometry.crossing_segments(x_new[keep], among=free[kept]))):
                continue
            change = geometry.polygon_area(x[keep]) - area
            if best is None or abs(change) < abs(best[0]):
                best = (change, chain)
        if best is None:
            return False
        change, chain = best
        self.remesh(drop=loop[sorted(chain)])
        self.fold_cuts += 1
        self.fold_cut_area += change
        return True

    def _is_touchdown(self, x_new, quality):
        """True if every flattened or inverted triangle has two vertices on the bed or the upper wall after the move."""
        eps = self.boundary_tolerance
        on_contact = (x_new[:, 1] <= eps) | (x_new[:, 0] <= eps)
        bad = geometry.cell_nodes(self.mesh)[quality <= 0.0]
        return bool(np.all(on_contact[bad].sum(axis=1) >= 2))

    def _is_last_step(self):
        """True if :meth:`run` stops after this step (t_max reached, or the whole mass at rest)."""
        s = self.scenario
        speed = float(np.linalg.norm(self.problem.u.x.array.reshape(-1, 2), axis=1).max())
        started = self._flow_started or speed > 10 * s.rest_speed
        return self.t >= s.t_max - 0.5 * s.dt or (started and speed < s.rest_speed)

    def at_rest(self):
        return self._flow_started and self.series["max_speed"][-1] < self.scenario.rest_speed

    def run(self):
        """Step until rest or t_max; return a :class:`CollapseResult`."""
        s = self.scenario
        reason = f"t_max = {s.t_max} s reached"
        while self.t < s.t_max - 0.5 * s.dt:
            self.step()
            if self.at_rest():
                reason = f"at rest (max |u| < {s.rest_speed} m/s)"
                break
            if self.checkpoint_path and time.perf_counter() - self._last_checkpoint >= self.checkpoint_interval:
                self.write_checkpoint(self.checkpoint_path)
        self.snapshots.append(self.final_snapshot or self.snapshot())
        return CollapseResult(s, {k: np.asarray(v) for k, v in self.series.items()}, self.snapshots,
                              self.metrics(), reason, self.area0)

    # ------------------------------------------------------------ checkpoints
    #: Attributes of a run saved as they are (the mesh and the problem are rebuilt).
    _CHECKPOINTED = ("t", "k", "series", "snapshots", "_pending_snapshots", "remesh_count", "closed_notches",
                     "final_snapshot", "total_iterations", *RUN_EVENTS, "_flow_started", "_linear_algebra",
                     "area0", "potential_energy0", "_step_dt", "_step_multiple", "_gate_facets_now",
                     "_operator_stale")

    def write_checkpoint(self, path):
        """Write the whole state of the run to ``path`` (pickle; atomically, via ``path.part``).

        The mesh is stored as its :class:`~solver.remesh.MeshSource` with
        the current node positions, the problem as its set-up time and
        :meth:`ViscoplasticProblem.state`.
        """
        if self._mesh_source is None:
            return False
        data = dict(version=CHECKPOINT_VERSION, scenario=self.scenario.as_dict(),
                    elapsed=time.perf_counter() - self._wall0,
                    mesh_source=self._mesh_source._asdict(), setup_time=self._setup_time,
                    positions=self.mesh.geometry.x.copy(), problem_state=self.problem.state(),
                    problem_costs=dict(self.problem.linear_algebra),
                    material_coordinates=self.material_coordinates.x.array.copy(),
                    attributes={name: getattr(self, name) for name in self._CHECKPOINTED})
        with atomic_output(path) as partial, open(partial, "wb") as fh:
            pickle.dump(data, fh, protocol=pickle.HIGHEST_PROTOCOL)
            fh.flush()
            os.fsync(fh.fileno())
        self._last_checkpoint = time.perf_counter()
        return True

    @classmethod
    def from_checkpoint(cls, path, scenario: Scenario, progress=None, checkpoint_interval=300.0):
        """The run saved in ``path`` by :meth:`write_checkpoint`, ready to go on (and to checkpoint to ``path``).

        Raises :class:`CheckpointError` if the file is unreadable, of another
        format version, or of a scenario with other settings.
        """
        try:
            with open(path, "rb") as fh:
                data = pickle.load(fh)
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ValueError) as err:
            raise CheckpointError(path, None, f"not a readable checkpoint ({type(err).__name__}: {err})") from None
        if not isinstance(data, dict) or data.get("version") != CHECKPOINT_VERSION:
            raise CheckpointError(path, data.get("version") if isinstance(data, dict) else None,
                                  f"checkpoint format version must be {CHECKPOINT_VERSION}")
        if data["scenario"] != scenario.as_dict():
            changed = sorted(k for k in set(data["scenario"]) | set(scenario.as_dict())
                             if data["scenario"].get(k) != scenario.as_dict().get(k))
            raise CheckpointError(path, changed, "the checkpoint is of a scenario with other settings")
        source = generation.MeshSource(**data["mesh_source"])
        run = cls.__new__(cls)
        run._start(scenario, progress, path, checkpoint_interval)
        # the problem as it was built (time, dt, node positions), then its state on the current positions
        run.t, run._step_dt = data["setup_time"], data["attributes"]["_step_dt"]
        run._setup(*generation.mesh_from_source(source), source=source)
        run.mesh.geometry.x[:] = data["positions"]
        run.problem.restore(data["problem_state"])
        run.problem.linear_algebra = dict(data["problem_costs"])
        run.material_coordinates.x.array[:] = data["material_coordinates"]
        for name, value in data["attributes"].items():
            setattr(run, name, value)
        run.restarts += 1
        run._wall0 = time.perf_counter() - data["elapsed"]
        return run

    def partial_result(self, cause):
        """The run up to a failure: the time series so far, the snapshots taken and the current state.

        ``stop_reason`` is ``"failed: <cause>"``; ``None`` if no step was completed.
        """
        if not self.series["time"]:
            return None
        snapshots = self.snapshots + [self.snapshot()]
        return CollapseResult(self.scenario, {k: np.asarray(v) for k, v in self.series.items()}, snapshots,
                              self.metrics(), f"failed: {cause}", self.area0)

    def metrics(self):
        s, ts = self.scenario, self.series
        return dict(
            deposit_metrics(ts["time"], ts["front_position"], ts["wall_thickness"], ts["area"], self.area0,
                            s.r0, s.front_stop_speed),
            steps=int(self.k), total_iterations=int(self.total_iterations),
            remeshes=int(self.remesh_count), wall_time=float(time.perf_counter() - self._wall0),
            **self.linear_algebra_costs(), **self.run_events())

    def run_events(self):
        """Counts of the remedies applied and of the restarts (:data:`~solver.fields.RUN_EVENTS`)."""
        return {name: (int if field.units == "1" else float)(getattr(self, name))
                for name, field in RUN_EVENTS.items()}


def resumable_simulation(scenario: Scenario, checkpoint_path=None, checkpoint_interval=300.0, progress=None,
                         initial_mesh=None, log=None):
    """A :class:`CollapseSimulation` that checkpoints to ``checkpoint_path``, continued from it if it holds a
    checkpoint of this scenario (one of other settings, or damaged, is ignored and later replaced).

    ``log`` (a callable taking a message) hears whether the run resumed.
    Remove the checkpoint when the run has ended (:func:`remove_checkpoint`).
    """
    if checkpoint_path and os.path.exists(checkpoint_path):
        try:
            simulation = CollapseSimulation.from_checkpoint(checkpoint_path, scenario, progress, checkpoint_interval)
            if log:
                log(f"[{scenario.name}] resumed from {checkpoint_path} at step {simulation.k}, "
                    f"t = {simulation.t:.4f} s")
            return simulation
        except CheckpointError as err:
            if log:
                log(f"[{scenario.name}] ignoring the checkpoint: {err}")
    return CollapseSimulation(scenario, progress, initial_mesh=initial_mesh, checkpoint_path=checkpoint_path,
                              checkpoint_interval=checkpoint_interval)


def remove_checkpoint(path):
    if path and os.path.exists(path):
        os.remove(path)


def run_collapse(scenario: Scenario, progress=None) -> CollapseResult:
    """Run one scenario from release to rest (or t_max)."""
    return CollapseSimulation(scenario, progress).run()

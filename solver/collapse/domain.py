"""The material domain of a collapse run: its mesh, the problem posed on it, its motion and its remeshing.

The granular mass is followed in a Lagrangian frame: the mesh moves with
the material, so the convective term of eq. (26) vanishes from the step-1
operator.  A :class:`MaterialDomain` is the domain between two remeshings:
one mesh (its topology fixed), the
:class:`~solver.alg.problem.ViscoplasticProblem` of the backward-Euler step
(26)-(30) on it, and the material coordinates of its nodes.  Of the four
parts of a time step (:mod:`solver.collapse.simulation`) it does 1, 3 and 4:

- part 1, the boundary conditions: the bed and the upper wall, and the gate
  while it is down (:mod:`solver.collapse.gate`), whose covered facets
  change as the gate rises (:meth:`MaterialDomain.cover_gate`);
- part 3, the move ``x^k = x^{k-1} + dt u^k`` at the vertices, with the
  area-consistent boundary correction of :mod:`solver.mesh.motion`; nodes
  pushed through the bed or the upper wall are put back on it.  A move is
  first tried (:class:`TrialMove`): it is valid if no triangle inverts and
  the free surface does not cross itself.  An invalid one is a touchdown
  (:meth:`MaterialDomain.is_touchdown`) or a fold to cut
  (:meth:`MaterialDomain.fold_cut`), see :mod:`solver.collapse.recovery`.
  A valid move lands the front's overhangs below h_min on the bed
  (:meth:`MaterialDomain.land_in_place`, :mod:`solver.mesh.landing`);
- part 4, the remesh: the boundary polygon of the domain
  (:meth:`MaterialDomain.remesh_polygon`: overhangs landed, notches closed,
  straight parts reduced to their ends, the free surface thinned, the area
  of the domain kept) is triangulated by gmsh with the size field of
  Section 3, and every state field is transferred onto the new domain
  (:meth:`MaterialDomain.take_fields_from`).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NamedTuple, Optional

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from solver.alg.problem import ViscoplasticProblem
from solver.alg.power import StepPowers
from solver.collapse.energy import power_record
from solver.mesh import generation, geometry, motion, transfer
from solver.mesh.envelope import polygon_surface_edges, surface_distance
from solver.mesh.landing import keep_area, land_overhangs, slide_contact_points
from solver.mesh.tags import BED, FREE_SURFACE, GATE, WALL
from solver.physics.boundary import FrictionlessSlip
from solver.physics.parameters import gravity_vector


def boundary_tolerance(scenario):
    """Distance (m) within which a node counts as on the bed, the wall or the gate plane."""
    return 1e-7 * scenario.h0


def size_field(scenario, points, fields):
    """The size field of Section 3 over the bounding box of ``points``, from a callable ``fields`` on
    points (N, 2) that returns their pressure (Pa) and speed (m/s)."""
    s = scenario
    return generation.SizeField.from_fields(fields, s.h_min, s.h_max, s.pressure_scale, s.size_speed,
                                            (points.min(axis=0), points.max(axis=0)), s.h_min / 2)


def initial_column_source(scenario, polygon=None, msh_path=None):
    """The :class:`~solver.mesh.generation.MeshSource` of :func:`initial_column_mesh`."""
    s = scenario
    if polygon is None:
        points = np.array([[0.0, 0.0], [s.r0, 0.0], [s.r0, s.h0], [0.0, s.h0]])
        kinds = np.array([BED, GATE if s.gate else FREE_SURFACE, FREE_SURFACE, WALL])
    else:
        points, kinds = np.asarray(polygon[0], dtype=float), np.asarray(polygon[1])
    top = points[:, 1].max()
    cos = math.cos(math.radians(s.theta))
    size = size_field(s, points, lambda p: (s.rho * s.g * cos * np.clip(top - p[:, 1], 0, None), np.zeros(len(p))))
    return generation.polygon_source(points, kinds, size, msh_path=msh_path)


def initial_column_mesh(scenario, polygon=None, msh_path=None):
    """Mesh of the column ``[0, r0] x [0, h0]`` (or ``polygon = (points, kinds)``, counter-clockwise,
    kinds as in :func:`solver.mesh.generation.mesh_polygon`) with the size field of a lithostatic pressure.

    Returns ``(mesh, facet_tags)``; ``msh_path`` also writes it as a gmsh file.
    """
    return generation.mesh_from_source(initial_column_source(scenario, polygon, msh_path))


class TrialMove(NamedTuple):
    """A move of the mesh tried before it is made: the vertex positions after it, the triangle qualities
    there, and the pairs of free-surface segments (loop positions) that meet there.

    The triangles can all keep their orientation while a thin tongue slides
    over another part of the domain: the mesh then overlaps itself, which
    only the boundary shows.
    """

    positions: np.ndarray
    quality: np.ndarray
    crossings: np.ndarray

    @property
    def valid(self):
        return not (self.quality.min() <= 0.0 or len(self.crossings))

    def defects(self):
        """What makes the move invalid, in words."""
        return " and ".join(
            ([f"{np.sum(self.quality <= 0)} triangles invert"] if self.quality.min() <= 0.0 else [])
            + ([f"the free surface crosses itself ({len(self.crossings)} pairs of segments)"]
               if len(self.crossings) else []))


class FoldCut(NamedTuple):
    """Boundary nodes whose removal cuts a fold, and the area (m^2) the cut adds (negative: cuts off)."""

    nodes: np.ndarray
    area_change: float


#: Grid spacing of the free-surface change of a remesh, in units of h_min.
SURFACE_CHANGE_SPACING = 0.125

class RemeshPolygon(NamedTuple):
    """The boundary a domain is remeshed from: vertices (counter-clockwise), segment kinds, the size field,
    how many vertices were dropped to close notches, the vertices landed and the area they filled
    (:func:`~solver.mesh.landing.land_overhangs`), the area given back to keep the domain's
    (:func:`~solver.mesh.landing.keep_area`), and how far the new free surface is from the old one,
    ``int |h_new - h_old| dx`` (m2, :func:`~solver.mesh.envelope.surface_distance`)."""

    points: np.ndarray
    kinds: np.ndarray
    size: generation.SizeField
    closed_notches: int
    landed: int = 0
    landing_area: float = 0.0
    area_given_back: float = 0.0
    surface_change: float = 0.0

    def source(self, label):
        """Triangulate with gmsh (:func:`~solver.mesh.generation.polygon_source`; ValueError if impossible)."""
        return generation.polygon_source(self.points, self.kinds, self.size, label=label)


@dataclass
class SavedDomain:
    """What rebuilds a :class:`MaterialDomain` exactly (a checkpoint holds it).

    The problem is rebuilt as it was built (from the mesh source, at time
    ``built_at``, on the source's node positions), then given the node
    positions and the problem's state of now.
    """

    mesh_source: dict               # MeshSource fields
    built_at: float                 # s
    positions: np.ndarray           # mesh.geometry.x now
    problem_state: dict             # ViscoplasticProblem.state()
    problem_costs: dict             # ViscoplasticProblem.linear_algebra
    material_coordinates: np.ndarray
    gate_facets: np.ndarray
    operator_stale: bool


class MaterialDomain:
    """The material domain between two remeshings (see the module docstring).

    Built at time ``built_at`` with the time step ``dt``; its problem reads
    omega_n from ``normal_stress_relaxation`` once per solve (an object
    with a method ``omega_n()``: the run's recovery policy); ``source`` is
    the mesh's
    :class:`~solver.mesh.generation.MeshSource` (None for a mesh given as
    such: such a domain cannot be checkpointed).  The material coordinates
    are left unset for the caller (:meth:`take_fields_from`, or the identity).
    """

    def __init__(self, scenario, gate, mesh, tags, *, source=None, built_at=0.0, dt, normal_stress_relaxation):
        s = scenario
        self.scenario, self.gate = scenario, gate
        self.tolerance = boundary_tolerance(s)
        self.mesh, self.tags = mesh, tags
        self.source, self.built_at = source, built_at
        gravity = gravity_vector(s.theta, s.g)
        self.problem = ViscoplasticProblem(
            mesh, tags, s.rheology, self._conditions(built_at), density=s.rho, gravity=gravity, dt=dt,
            normal_stress_relaxation=normal_stress_relaxation,
            settings=dataclasses.replace(s.algorithm, velocity_scale=math.sqrt(s.g * s.h0),
                                         strain_rate_scale=math.sqrt(s.g / s.h0),
                                         stress_scale=s.rho * s.g * s.h0))
        P1v = fem.VectorFunctionSpace(mesh, ("Lagrange", 1))
        self.material_coordinates = fem.Function(P1v, name="material_coordinates")
        self.node_to_V = geometry.vertex_dofs(mesh, self.problem.V)
        self.node_to_P = geometry.vertex_dofs(mesh, self.problem.P)
        self.node_to_X = geometry.vertex_dofs(mesh, P1v)
        #: facets the gate covers in the problem's boundary conditions; their nodes keep their x in a move
        self.gate_facets = np.zeros(0, np.int32)
        #: the step-1 operator must be re-assembled before the next solve (a new problem is assembled)
        self.operator_stale = False
        rho = fem.Constant(mesh, PETSc.ScalarType(s.rho))
        self._kinetic_energy = fem.form(0.5 * rho * ufl.inner(self.problem.u, self.problem.u) * ufl.dx)
        # E_p = -int rho f.x dx (J/m): the body force f is constant in slope coordinates
        self._potential_energy = fem.form(
            -rho * ufl.dot(fem.Constant(mesh, PETSc.ScalarType(tuple(gravity))), ufl.SpatialCoordinate(mesh))
            * ufl.dx)
        self._powers = StepPowers(self.problem)
        self.motion = motion.BoundaryMotion(
            geometry.boundary_loop(mesh), mesh.geometry.x[:, :2], self.problem.V.tabulate_dof_coordinates()[:, :2],
            tolerance=self.tolerance)

    def _conditions(self, t):
        """The boundary conditions of a problem built at time ``t`` (the gate while it is down)."""
        s = self.scenario
        present = set(np.unique(self.tags.values).tolist())
        conditions = {BED: s.bed_condition(), WALL: s.wall_condition()}
        if self.gate.active(t + s.dt) and GATE in present:
            conditions[GATE] = FrictionlessSlip()
        return {tag: c for tag, c in conditions.items() if tag in present}

    def take_fields_from(self, old: "MaterialDomain"):
        """Transfer every state field of ``old`` onto this domain: velocity (also as the previous one),
        stress deviator, strain rate multiplier, viscosity (of the local augmentation), material
        coordinates, and the Coulomb state of each boundary part, interpolated along it."""
        locator = transfer.PointLocator(old.mesh)
        p = self.problem
        transfer.transfer(old.problem.u, p.u, locator)
        p.set_previous_velocity(p.u)
        transfer.transfer(old.problem.sigma_dev, p.sigma_dev, locator)
        transfer.transfer(old.problem.gamma, p.gamma, locator)
        transfer.transfer(old.problem.viscosity_nodes, p.viscosity_nodes, locator)
        # a local augmentation parameter follows the transferred viscosity: refactorise before the next solve
        self.operator_stale = self.operator_stale or p.augmentation.local
        transfer.transfer(old.material_coordinates, self.material_coordinates, locator)
        old_parts = old.problem.coulomb_state()
        for tag, new in p.coulomb_state().items():
            if tag not in old_parts:
                continue
            previous = old_parts[tag]
            along = 1 - new.normal_axis
            order = np.argsort(previous.xy[:, along])
            coordinate = previous.xy[order, along]
            p.set_coulomb_state(tag, np.interp(new.xy[:, along], coordinate, previous.sigma_T[order]),
                                np.interp(new.xy[:, along], coordinate, previous.delta[order]))

    # ------------------------------------------------------------ quantities
    @property
    def boundary_loop(self):
        """Boundary nodes, counter-clockwise (the topology does not change: valid until the next remesh)."""
        return self.motion.loop

    def area(self):
        return float(np.abs(geometry.signed_areas(self.mesh)).sum())

    def kinetic_energy(self):
        """``E_k = int_Omega rho |u|^2 / 2 dx`` (J per metre of channel width)."""
        return float(fem.assemble_scalar(self._kinetic_energy))

    def step_rates(self, dt):
        """The rates of the energy budget (:data:`~solver.fields.POWER_SERIES`, W/m) of the step just solved
        with the time step ``dt``: call before the step is accepted and the mesh moves."""
        return power_record(self._powers.rates(dt))

    def potential_energy(self):
        """E_p = -int_Omega rho f.x dx (J per metre of channel width), f the gravity in slope coordinates."""
        return float(fem.assemble_scalar(self._potential_energy))

    def vertex_velocity(self):
        return self.problem.u.x.array.reshape(-1, 2)[self.node_to_V]

    def segment_kinds(self, points, t):
        """Kinds of the segments of a boundary polygon ``points`` in the step from ``t``: BED, WALL, the
        GATE where it will cover them at ``t + dt``, FREE_SURFACE elsewhere."""
        eps = self.tolerance
        nxt = np.roll(points, -1, axis=0)
        kinds = np.full(len(points), FREE_SURFACE)
        kinds[(points[:, 1] <= eps) & (nxt[:, 1] <= eps)] = BED
        kinds[(points[:, 0] <= eps) & (nxt[:, 0] <= eps)] = WALL
        kinds[self.gate.covers(points, nxt, t + self.scenario.dt)] = GATE
        return kinds

    # -------------------------------------------------------- the step's problem
    def cover_gate(self, t):
        """Part 1: the gate covers the facets above its edge at ``t`` (if the problem has a gate)."""
        if GATE in self.problem.boundary_conditions:
            self.gate_facets = self.gate.covered_facets(self.mesh, t)
            self.problem.set_part_facets(GATE, self.gate_facets, refactorise=False)
            self.operator_stale = True

    def use_time_step(self, dt):
        if self.problem.dt != dt:
            self.problem.set_time_step(dt, refactorise=False)
            self.operator_stale = True

    def assemble_if_stale(self):
        """Re-assemble the step-1 operator if the mesh, the gate or dt changed since it was assembled."""
        if self.operator_stale:
            self.problem.update_geometry()
            self.operator_stale = False

    # ------------------------------------------------------------------ moves
    def _moved_positions(self, dt):
        """Vertex positions after one step: Lagrangian, with the area-consistent boundary correction."""
        x = self.mesh.geometry.x[:, :2]
        u = self.vertex_velocity()
        on_gate = np.zeros(len(x), dtype=bool)
        on_gate[geometry.facet_nodes(self.mesh, self.gate_facets).ravel()] = True
        x_new = x + dt * u + self.motion.correction(
            x, u, self.problem.u.x.array.reshape(-1, 2), dt, fixed_x=on_gate)
        # material cannot cross the bed or the upper wall
        x_new[:, 1] = np.maximum(x_new[:, 1], 0.0)
        x_new[:, 0] = np.maximum(x_new[:, 0], 0.0)
        return x_new

    def trial_move(self, dt, t):
        """The :class:`TrialMove` of a move by ``dt`` in the step from ``t``."""
        x_new = self._moved_positions(dt)
        loop = self.boundary_loop
        kinds = self.segment_kinds(self.mesh.geometry.x[loop, :2], t)
        return TrialMove(x_new, geometry.shape_quality(self.mesh, x_new),
                         geometry.crossing_segments(x_new[loop], among=kinds == FREE_SURFACE))

    def accept(self, move: TrialMove):
        """Make the move: the nodes go to its positions; the operator must then be re-assembled."""
        self.mesh.geometry.x[:, :2] = move.positions
        self.operator_stale = True

    def is_touchdown(self, move: TrialMove):
        """True if every flattened or inverted triangle has two vertices on the bed or the upper wall after
        the move (free-surface material landing there)."""
        eps = self.tolerance
        x_new = move.positions
        on_contact = (x_new[:, 1] <= eps) | (x_new[:, 0] <= eps)
        bad = geometry.cell_nodes(self.mesh)[move.quality <= 0.0]
        return bool(np.all(on_contact[bad].sum(axis=1) >= 2))

    def fold_cut(self, move: TrialMove, t) -> Optional[FoldCut]:
        """The cut of the boundary fold that an inverting triangle, or two crossing segments, of ``move``
        span; None if there is none to cut.

        The corners of the fold are the vertices of the first inverted cell
        if they are all on the boundary, else the ends of the first pair of
        crossing segments.  Candidates: leave out one corner, or the chain of
        boundary vertices between two corners (the shorter way round); only
        free-surface vertices between free-surface segments are left out,
        so the bed, the wall and the gate keep their ends.  The candidate
        whose boundary is simple now and after the move and changes the
        area least is the cut.
        """
        x_new, crossings = move.positions, move.crossings
        loop = self.boundary_loop
        n = len(loop)
        position = {int(node): i for i, node in enumerate(loop)}
        bad = geometry.cell_nodes(self.mesh)[move.quality <= 0.0]
        corners = [position.get(int(v)) for v in bad[0]] if len(bad) else [None]
        if None in corners:
            if not len(crossings):
                return None
            i, j = crossings[0]
            corners = [i, (i + 1) % n, j, (j + 1) % n]
        x = self.mesh.geometry.x[:, :2]
        free = self.segment_kinds(x[loop], t) == FREE_SURFACE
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
            return None
        change, chain = best
        return FoldCut(loop[sorted(chain)], change)

    # ---------------------------------------------------------------- remesh
    def remesh_polygon(self, t, moved=None, drop=()) -> RemeshPolygon:
        """The boundary to remesh the domain from in the step from ``t``, with the adaptive size field of the
        current pressure and speed; its area is that of the boundary it is made from (overhangs landed,
        notches closed, the free surface thinned, and the area change given back).

        ``moved`` (vertex positions after a move) gives the moved domain's
        boundary instead (used when the move flattens triangles: the fields
        are still those of the current mesh, at the new points); ``drop``:
        boundary nodes left out (a :class:`FoldCut`).
        """
        loop = self.boundary_loop
        loop = loop[~np.isin(loop, np.asarray(drop, dtype=loop.dtype))]
        points = (self.mesh.geometry.x[loop, :2] if moved is None else moved[loop]).copy()
        locator = transfer.PointLocator(self.mesh)
        size = size_field(self.scenario, points, lambda pts: self._pressure_and_speed(locator, pts))
        # the area kept: the current domain's (a move keeps it: the P2 flux through the boundary sums to zero)
        area = geometry.polygon_area(self.mesh.geometry.x[loop, :2])
        kinds = self.segment_kinds(points, t)
        before = polygon_surface_edges(points, kinds, BED)
        landing = land_overhangs(points, kinds, self.scenario.h_min, self.tolerance)
        points, kinds, closed = close_notches(landing.points, landing.kinds, self.tolerance)
        # straight parts keep their end points only; gmsh subdivides them
        # with the size field; the free surface keeps its vertices, thinned
        points, kinds = simplify_boundary(points, kinds, size)
        given_back = area - geometry.polygon_area(points)
        points = keep_area(points, kinds, area)
        # the remesh's change of the boundary's shape, which the area ledger does not see (a diagnostic)
        change, _ = surface_distance(before, polygon_surface_edges(points, kinds, BED),
                                     SURFACE_CHANGE_SPACING * self.scenario.h_min)
        return RemeshPolygon(points, kinds, size, closed, landing.landed, landing.filled_area, given_back, change)

    def _pressure_and_speed(self, locator, points):
        """The pressure (Pa) and the speed (m/s) at points (N, 2), in the closest cell outside the domain."""
        cells = locator.cells(points)
        return (locator.evaluate(self.problem.p, points, cells)[:, 0],
                np.linalg.norm(locator.evaluate(self.problem.u, points, cells), axis=1))

    def land_in_place(self, t):
        """Land the overhangs of the current boundary on this mesh (:func:`~solver.mesh.landing.slide_contact_points`,
        the area given back): the :class:`~solver.mesh.landing.Landing` (``landed`` 0: nothing to land), or None
        if a landing needs a remesh (several vertices land, a pocket closes, or a triangle would invert)."""
        loop = self.boundary_loop
        points = self.mesh.geometry.x[loop, :2]
        kinds = self.segment_kinds(points, t)
        landing = slide_contact_points(points, kinds, self.scenario.h_min, self.tolerance)
        if landing is None or not landing.landed:
            return landing
        x = self.mesh.geometry.x[:, :2].copy()
        x[loop] = keep_area(landing.points, kinds, geometry.polygon_area(points))
        if geometry.shape_quality(self.mesh, x).min() <= 0.0:
            return None
        self.mesh.geometry.x[:, :2] = x
        self.operator_stale = True
        return landing

    # ------------------------------------------------------------ checkpoints
    def saved(self) -> Optional[SavedDomain]:
        """The :class:`SavedDomain` of now; None without a mesh source."""
        if self.source is None:
            return None
        return SavedDomain(mesh_source=self.source._asdict(), built_at=self.built_at,
                           positions=self.mesh.geometry.x.copy(), problem_state=self.problem.state(),
                           problem_costs=dict(self.problem.linear_algebra),
                           material_coordinates=self.material_coordinates.x.array.copy(),
                           gate_facets=self.gate_facets, operator_stale=self.operator_stale)

    def restore(self, saved: SavedDomain):
        """Give a domain rebuilt from ``saved.mesh_source`` at ``saved.built_at`` the state saved."""
        self.mesh.geometry.x[:] = saved.positions
        self.problem.restore(saved.problem_state)
        self.problem.linear_algebra = dict(saved.problem_costs)
        self.material_coordinates.x.array[:] = saved.material_coordinates
        self.gate_facets = saved.gate_facets
        # a local augmentation parameter follows the restored viscosity (as at the step that saved it)
        self.operator_stale = saved.operator_stale or self.problem.augmentation.local


def close_notches(points, kinds, tolerance):
    """Drop free-surface vertices that have landed on the bed or the wall inside the free surface; returns the
    points, kinds and the number dropped.

    Such a vertex is the tip of an air notch under an overhang (a front
    rolling over an adhering bed); keeping it would pinch a piece of the
    mass off.  Dropping it fills the notch; the area added shows in the
    mass balance.
    """
    inside_free = (kinds == FREE_SURFACE) & (np.roll(kinds, 1) == FREE_SURFACE)
    drop = inside_free & ((points[:, 1] <= tolerance) | (points[:, 0] <= tolerance))
    return points[~drop], kinds[~drop], int(drop.sum())


def simplify_boundary(points, kinds, size):
    """The boundary polygon gmsh gets: every straight part (bed, wall, gate) by its ends only, the free
    surface thinned to the size field (:func:`~solver.mesh.generation.coarsen_polyline`)."""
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

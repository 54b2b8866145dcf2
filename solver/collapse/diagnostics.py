"""Diagnostics of a collapse run: the record of each step, snapshots, front stop time t_f, surface profile
h(x), the metrics r_f, h_f, t_f, and the cost of the linear algebra.

After each time step (eqs. 26-30: solved, moved, perhaps remeshed) the run
records one value of every :data:`~solver.fields.TIME_SERIES` quantity
(:func:`step_record`) and at the snapshot times keeps the state on the mesh
of that time (:func:`take_snapshot`).  The deposit functions serve the
running simulation (:mod:`solver.collapse`) and the post-processing of
archived results (:mod:`solver.io.archive`), so a metric recomputed from a
NetCDF file equals the one printed by the run.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict

import numpy as np

from solver.alg.residuals import OPTIMALITY_RESIDUALS
from solver.fields import CELL_FIELDS
from solver.mesh import geometry
from solver.mesh.envelope import upper_envelope

FRONT_SPEED_WINDOW = 0.02
#: An edge lies on the bed when both its ends are within this height of it (m).
BED_TOLERANCE = 1e-9
#: Points of the free-surface profile h(x) of a snapshot, along the whole bed.
PROFILE_POINTS = 801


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


def take_snapshot(domain, t, bed_length):
    """The state of a :class:`~solver.collapse.domain.MaterialDomain` at time ``t`` as a :class:`Snapshot`
    (vertex values and cell means; the surface profile over ``[0, bed_length]``)."""
    p = domain.problem
    u = domain.vertex_velocity()
    fields = p.nodal_fields()
    cells = p.Qs.dofmap.list.array.reshape(-1, 3)
    X = domain.material_coordinates.x.array.reshape(-1, 2)[domain.node_to_X]
    loop = domain.boundary_loop
    x = domain.mesh.geometry.x[:, :2]
    x_grid = np.linspace(0.0, bed_length, PROFILE_POINTS)
    return Snapshot(
        time=t, vertices=x.copy(), triangles=geometry.cell_nodes(domain.mesh).copy(),
        node_fields=dict(velocity_x=u[:, 0].copy(), velocity_y=u[:, 1].copy(),
                         speed=np.linalg.norm(u, axis=1), pressure=p.p.x.array[domain.node_to_P].copy(),
                         material_x=X[:, 0].copy(), material_y=X[:, 1].copy()),
        cell_fields={name: fields[name][cells].mean(axis=1) for name in CELL_FIELDS},
        boundary_edges=np.column_stack([loop, np.roll(loop, -1)]),
        boundary_kinds=domain.segment_kinds(x[loop], t),
        surface_x=x_grid, surface_h=surface_profile(domain.mesh, x_grid))


def step_record(domain, result, *, t, dt, remeshed, potential_energy0, gate_height, wall_time, linear_solves,
                powers, solved_kinetic_energy):
    """The :data:`~solver.fields.TIME_SERIES` values of the step that ended at ``t``: ``result`` of its
    solve, ``linear_solves`` its ``(factorisations, back-substitutions)``, ``powers`` the rates of its energy
    budget (:meth:`~solver.collapse.domain.MaterialDomain.step_rates`) and ``solved_kinetic_energy`` its E_k,
    both taken before the move; the domain after its move (and remesh, if ``remeshed``)."""
    kinetic_energy = domain.kinetic_energy()
    x = domain.mesh.geometry.x
    on_wall = x[:, 0] <= domain.tolerance
    u = domain.problem.u.x.array.reshape(-1, 2)
    return dict(
        time=t, dt=dt, iterations=result.iterations,
        step_factorisations=int(linear_solves[0]), step_back_substitutions=int(linear_solves[1]),
        residual_strain_rate=result.final_residuals["strain_rate"],
        residual_stress=result.final_residuals["stress"],
        residual_velocity=result.final_residuals["velocity"],
        residual_slip=result.final_residuals["slip"],
        **{f"residual_{name}": result.final_residuals[name] for name in OPTIMALITY_RESIDUALS},
        front_position=float(x[:, 0].max()),
        wall_thickness=float(x[on_wall, 1].max()) if on_wall.any() else 0.0,
        kinetic_energy=kinetic_energy,
        mesh_kinetic_energy_change=kinetic_energy - solved_kinetic_energy,
        potential_energy_released=potential_energy0 - domain.potential_energy(),
        max_speed=float(np.linalg.norm(u, axis=1).max()),
        area=domain.area(), gate_height=gate_height,
        remeshed=int(remeshed), wall_time=wall_time, **powers)


def add_costs(totals, costs):
    """Add the linear-algebra counts and times ``costs`` of one problem to ``totals`` (in place); returns it."""
    for key, value in costs.items():
        totals[key] = totals.get(key, 0) + value
    return totals


def linear_algebra_costs(totals, wall, steps):
    """Mean factorisation and back-substitution times (s) from the ``totals`` of the run's problems, and the
    cost-floor ratio wall / (steps x (factorisation + back-substitution)): 1 would be one linear solve per step."""
    factorisation = totals["factorisation_seconds"] / max(totals["factorisations"], 1)
    back_substitution = totals["back_substitution_seconds"] / max(totals["back_substitutions"], 1)
    floor = max(steps, 1) * (factorisation + back_substitution)
    return dict(factorisations=int(totals["factorisations"]), back_substitutions=int(totals["back_substitutions"]),
                factorisation_time=factorisation, back_substitution_time=back_substitution,
                cost_floor_ratio=wall / floor if floor > 0 else float("nan"))


def run_metrics(scenario, state, current_costs, wall_time, events):
    """The metrics of a run so far: :data:`~solver.fields.METRICS` and :data:`~solver.fields.SOLVER_COSTS` from
    its :class:`~solver.collapse.checkpoint.RunState` ``state``, the linear-algebra costs of its current
    problem and its ``wall_time``; ``events`` the :data:`~solver.fields.RUN_EVENTS` counts."""
    s, ts = scenario, state.series
    totals = add_costs(dict(state.linear_algebra), current_costs)
    return dict(
        deposit_metrics(ts["time"], ts["front_position"], ts["wall_thickness"], ts["area"], state.area0,
                        s.r0, s.front_stop_speed),
        steps=int(state.k), total_iterations=int(state.total_iterations),
        remeshes=int(state.remesh_count), wall_time=float(wall_time),
        **linear_algebra_costs(totals, wall_time, state.k), **events)


def front_stop_time(times, front, threshold, window=FRONT_SPEED_WINDOW):
    """t_f (s): from this time on, the front's mean speed over every ``window`` (s) stays below ``threshold`` (m/s).

    The speed of window ``[t_i, t_i + window]`` is a forward difference to
    the first sample at or after its end (steps may vary in length); a
    window that would end after the last sample is not measured.  t_f is
    the start of the first window after the last one faster than the
    threshold.
    """
    times, front = np.asarray(times, float), np.asarray(front, float)
    if len(times) < 2:
        return float(times[-1]) if len(times) else 0.0
    # 1e-6 of the window: a sample that ends a window up to round-off of the times ends it
    reach = times + window * (1.0 - 1e-6)
    ends = np.minimum(np.searchsorted(times, reach), len(times) - 1)
    measured = times[ends] >= reach
    span = np.where(measured, times[ends] - times, 1.0)
    moving = np.flatnonzero(measured & ((front[ends] - front) / span > threshold))
    return float(times[moving[-1] + 1]) if len(moving) else float(times[0])


def surface_profile(mesh, x_grid):
    """Free-surface height h(x) (m): the upper envelope (:func:`~solver.mesh.envelope.upper_envelope`) of the
    non-bed boundary edges of ``mesh`` at ``x_grid``."""
    facets = geometry.exterior_facets(mesh)
    ends = mesh.geometry.x[geometry.facet_nodes(mesh, facets), :2]
    not_bed = ~np.all(np.abs(ends[:, :, 1]) < BED_TOLERANCE, axis=1)
    return upper_envelope(ends[not_bed], x_grid)


def deposit_metrics(time, front_position, wall_thickness, area, initial_area, r0, front_stop_speed):
    """r_f, h_f, t_f and the mass balance from the time series of a run.

    r_f = x_f(T) - r0 (m), h_f the thickness at the upper wall at the end
    (m), t_f from :func:`front_stop_time`, mass drift = A(T)/A(0) - 1.
    """
    time, front, area = np.asarray(time), np.asarray(front_position), np.asarray(area)
    deviation = area / initial_area - 1.0
    return dict(
        runout=float(front[-1] - r0),
        final_height=float(np.asarray(wall_thickness)[-1]),
        front_stop_time=front_stop_time(time, front, front_stop_speed),
        end_time=float(time[-1]),
        mass_drift=float(deviation[-1]),
        max_mass_deviation=float(np.abs(deviation).max()),
    )

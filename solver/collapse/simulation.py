"""Granular column collapse in time: the time loop and the time step.

Each time step ``k`` (backward Euler, eqs. 26-30) is made of four parts,
each owned by a collaborator of :class:`CollapseSimulation`:

1. the gate's lower edge is at ``y_b = V_b t^k``: the column face above it
   is a frictionless no-penetration boundary, below it the face is free
   (:mod:`solver.collapse.gate`);
2. the ALG iteration (:mod:`solver.alg.problem`) gives ``u^k`` on the
   current domain, warm-started from the previous step;
3. the mesh moves with the material, ``x^k = x^{k-1} + dt u^k`` at the
   vertices (Lagrangian frame, so the convective term of (26) vanishes
   from the step-1 operator); nodes pushed through the bed or the upper
   wall are put back on it (:mod:`solver.collapse.domain`);
4. when the worst triangle degrades below ``remesh_quality``, or every
   ``remesh_every`` steps, the domain is remeshed with gmsh (size field of
   Section 3) and every state field is transferred
   (:mod:`solver.collapse.domain`).

After the step its diagnostics are recorded (:mod:`solver.collapse.diagnostics`).
The run ends when the whole mass is at rest (``max |u|`` below ``rest_speed``
after the flow has started) or at ``t_max``.  With ``dt_control =
"courant"`` a step is a power-of-two multiple of ``dt`` (see
:func:`next_step_multiple`).

A failed solve (part 2) or an invalid move (part 3) gets the remedies of
:mod:`solver.collapse.recovery` (relaxed retry, time-step cuts,
touchdowns, split moves, fold cuts), each counted in the run's metrics; the
front reaching the end of the bed has none (``bed_length`` is a setting).
A run that stops raises :class:`SimulationError` naming scenario, step,
time and cause; :meth:`CollapseSimulation.partial_result` keeps what it
produced.  With ``checkpoint_path`` the run writes its whole state there
every ``checkpoint_interval`` seconds of wall time
(:mod:`solver.collapse.checkpoint`); :meth:`CollapseSimulation.from_checkpoint`
continues it, step for step as the uninterrupted run.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional

import numpy as np

from solver.collapse.checkpoint import (CHECKPOINT_VERSION, Checkpointer, CheckpointError, RunState,  # noqa: F401
                                        check_same_shapes)
from solver.collapse.diagnostics import Snapshot, add_costs, run_metrics, step_record, take_snapshot
from solver.collapse.domain import (MaterialDomain, boundary_tolerance, initial_column_mesh,  # noqa: F401
                                    initial_column_source)
from solver.collapse.gate import Gate
from solver.collapse.recovery import RecoveryPolicy, RemediesExhausted, Remedy, StepFailure
from solver.collapse.scenario import Scenario
from solver.errors import ConvergenceError, FactorisationError
from solver.fields import RUN_EVENTS
from solver.mesh import generation


class SimulationError(RuntimeError):
    """A collapse run cannot go on; the message names scenario, step, time and cause."""


@dataclass
class CollapseResult:
    scenario: Scenario
    time_series: Dict[str, np.ndarray]
    snapshots: List[Snapshot]
    metrics: Dict[str, float]
    stop_reason: str = ""
    initial_area: float = float("nan")   # m2


class CollapseSimulation:
    """One collapse run of a :class:`~solver.collapse.scenario.Scenario`.

    ``run()`` steps to the end and returns a :class:`CollapseResult`;
    ``step()`` advances one time step (for users who drive the loop).
    The initial domain is the scenario's column, ``initial_polygon``, or a
    ready ``initial_mesh``: a :class:`~solver.mesh.generation.MeshSource`
    (e.g. from :func:`solver.mesh.generation.read_mesh_source`) or
    ``(mesh, facet_tags)``, tagged as :func:`initial_column_mesh` does.
    ``checkpoint_path``: see the module docstring (checkpoints need a mesh
    source: from the first remesh on if the initial mesh is given as
    ``(mesh, facet_tags)``).

    The run's parts: ``state`` (:class:`~solver.collapse.checkpoint.RunState`:
    ``t``, ``k``, ``series``, ``snapshots``, ``remesh_count``, ... are read
    through it), ``domain`` (:class:`~solver.collapse.domain.MaterialDomain`:
    ``mesh``, ``problem``, ``material_coordinates``), ``gate``, ``recovery``
    (:class:`~solver.collapse.recovery.RecoveryPolicy`: the counts of
    :data:`~solver.fields.RUN_EVENTS`, :meth:`run_events`, and the omega_n
    every problem of the run solves with) and ``checkpointer``.
    """

    def __init__(self, scenario: Scenario, progress: Optional[Callable[[dict], None]] = None,
                 initial_polygon=None, initial_mesh=None, checkpoint_path=None, checkpoint_interval=300.0):
        self._start(scenario, progress, checkpoint_path, checkpoint_interval, RunState.start(scenario))
        if initial_mesh is None:
            initial_mesh = initial_column_source(scenario, initial_polygon)
        if isinstance(initial_mesh, generation.MeshSource):
            self._build_domain(*generation.mesh_from_source(initial_mesh), source=initial_mesh)
        else:
            self._build_domain(*initial_mesh)
        self.state.area0 = self.area()
        self.state.potential_energy0 = self.domain.potential_energy()

    def _start(self, scenario, progress, checkpoint_path, checkpoint_interval, state: RunState):
        """The run with ``state``, before it has a domain."""
        self.scenario = scenario
        self.progress = progress
        self.state = state
        self.gate = Gate(scenario, boundary_tolerance(scenario))
        self.recovery = RecoveryPolicy(state.events)
        self._wall_start = time.perf_counter()
        self.checkpointer = Checkpointer(checkpoint_path, checkpoint_interval)

    # the state, the domain and the counts, read as attributes of the run
    t = property(lambda self: self.state.t, doc="time (s) of the current state")
    k = property(lambda self: self.state.k, doc="steps taken")
    series = property(lambda self: self.state.series, doc="TIME_SERIES name -> values so far, one a step")
    snapshots = property(lambda self: self.state.snapshots, doc="the snapshots taken so far")
    remesh_count = property(lambda self: self.state.remesh_count)
    area0 = property(lambda self: self.state.area0, doc="area (m2) of the initial domain")
    potential_energy0 = property(lambda self: self.state.potential_energy0, doc="J/m, of the initial domain")
    total_iterations = property(lambda self: self.state.total_iterations,
                                doc="nonlinear iterations of the step solver so far")
    mesh = property(lambda self: self.domain.mesh)
    problem = property(lambda self: self.domain.problem)
    tags = property(lambda self: self.domain.tags, doc="the mesh's facet tags")
    material_coordinates = property(lambda self: self.domain.material_coordinates)

    # --------------------------------------------------------------- domains
    def _build_domain(self, mesh, tags, source=None, previous: Optional[MaterialDomain] = None, built_at=None):
        """Make the domain on a (new) mesh, built at ``built_at`` (default: now); transfer the fields from
        ``previous`` if given, and free its problem."""
        self.domain = MaterialDomain(
            self.scenario, self.gate, mesh, tags, source=source, built_at=self.t if built_at is None else built_at,
            dt=self.state.step_dt, normal_stress_relaxation=self.recovery)
        if previous is None:
            self.domain.material_coordinates.interpolate(lambda x: x[:2])
        else:
            self.domain.take_fields_from(previous)
            add_costs(self.state.linear_algebra, previous.problem.linear_algebra)
            previous.problem.destroy()

    def remesh(self, moved=None, drop=()):
        """Remesh the current domain with the adaptive size field and transfer every state field.

        ``moved`` (vertex positions after a step) remeshes the moved domain
        instead, with the fields taken from the current mesh at the new
        points (used when the move flattens triangles: see :meth:`_move_mesh`).
        ``drop``: boundary nodes left out of the new boundary (a fold cut).
        """
        polygon = self.domain.remesh_polygon(self.t, moved, drop)
        self.recovery.remeshed(polygon)
        try:
            source = polygon.source(label=f"scenario '{self.scenario.name}', step {self.k}, t = {self.t:.4f} s, "
                                          "remesh")
        except ValueError as err:
            self._fail(f"remeshing is impossible: {err}")
        self._build_domain(*generation.mesh_from_source(source), source=source, previous=self.domain)
        self.state.remesh_count += 1

    def invalidate_operator(self):
        """The step-1 operator must be re-assembled before the next solve (its problem was changed from outside)."""
        self.domain.operator_stale = True

    # ------------------------------------------------------------ diagnostics
    def area(self):
        return self.domain.area()

    def snapshot(self):
        """The current state as a :class:`Snapshot` (vertex values and cell means)."""
        return take_snapshot(self.domain, self.t, self.scenario.bed_length)

    def _take_due_snapshots(self):
        pending = self.state.pending_snapshots
        while pending and self.t >= pending[0] - 0.5 * self.scenario.dt:
            pending.pop(0)
            self.snapshots.append(self.snapshot())

    def _record(self, result, remeshed, dt, linear_solves, powers, solved_kinetic_energy):
        values = step_record(self.domain, result, t=self.t, dt=dt, remeshed=remeshed, linear_solves=linear_solves,
                             powers=powers, solved_kinetic_energy=solved_kinetic_energy,
                             potential_energy0=self.state.potential_energy0,
                             gate_height=self.gate.recorded_height(self.t),
                             wall_time=time.perf_counter() - self._wall_start)
        for name, value in values.items():
            self.series[name].append(value)
        return values

    def metrics(self):
        """:data:`~solver.fields.METRICS`, :data:`~solver.fields.SOLVER_COSTS` and the run's events so far."""
        return run_metrics(self.scenario, self.state, self.problem.linear_algebra,
                           time.perf_counter() - self._wall_start, self.run_events())

    def run_events(self):
        """Counts of the remedies applied and of the restarts (:data:`~solver.fields.RUN_EVENTS`)."""
        return self.recovery.counts()

    # ------------------------------------------------------------------ steps
    def _fail(self, cause):
        raise SimulationError(f"scenario '{self.scenario.name}', step {self.k}, t = {self.t:.4f} s: {cause}")

    def step(self):
        """Advance one time step (as sub-steps if a remedy cut it); returns the diagnostics of its last part."""
        s, state = self.scenario, self.state
        state.k += 1
        n = int(round(self.t / s.dt))       # the time grid of dt
        state.step_multiple = self._next_step_multiple(n)
        t_end = (n + state.step_multiple) * s.dt
        try:
            return self._advance(t_end, state.step_multiple * s.dt, self.recovery.step_cuts(), t_end)
        except RemediesExhausted as exhausted:
            self._fail(str(exhausted))
        except FactorisationError as err:
            # the operator of a fresh mesh (a remedy's remesh) could not be factorised either
            self._fail(str(err))
        finally:
            self.recovery.end_step()

    def pose_next_step(self):
        """The problem of the step :meth:`step` takes next, posed (the gate at its end, its dt, the operators
        assembled) but not solved; returns ``(problem, t_end, dt)``.  For measuring a step solver on the
        run's own steps; :meth:`step` poses the step again (the same way) before solving it."""
        s = self.scenario
        n = int(round(self.t / s.dt))
        dt = self._next_step_multiple(n) * s.dt
        t_end = n * s.dt + dt
        self.domain.cover_gate(t_end)
        self.domain.use_time_step(dt)
        self.domain.assemble_if_stale()
        return self.problem, t_end, dt

    def _next_step_multiple(self, n):
        """m of the next step m dt (:func:`next_step_multiple`), U the last max |u| or the gate's speed; the
        step ends by the next snapshot time (on the grid of dt: at it)."""
        s = self.scenario
        speed = self.series["max_speed"][-1] if self.series["max_speed"] else 0.0
        if self.gate.active(self.t + s.dt):
            speed = max(speed, s.gate_speed)
        pending = self.state.pending_snapshots
        return next_step_multiple(s, n, speed, self.state.step_multiple, until=pending[0] if pending else None)

    def _advance(self, t_end, dt, cuts_left, step_end):
        """Advance from ``t_end - dt`` to ``t_end``; on a failed solve, retry on a fresh mesh with the normal
        stress relaxed, then as two steps of dt/2."""
        saved = self.problem.state()
        try:
            return self._substep(t_end, dt, step_end)
        except StepFailure as failure:
            remedy = self.recovery.remedy_for_failed_solve(failure, dt, cuts_left)
            self.problem.restore(saved)
            self.recovery.applied(remedy)
            if remedy is Remedy.RELAXED_RETRY:
                self.remesh()
                return self._advance(t_end, dt, cuts_left, step_end)
            self._advance(t_end - dt / 2, dt / 2, cuts_left - 1, step_end)
            return self._advance(t_end, dt / 2, cuts_left - 1, step_end)

    def _substep(self, t_end, dt, step_end):
        s, state, domain = self.scenario, self.state, self.domain
        domain.cover_gate(t_end)
        domain.use_time_step(dt)
        state.step_dt = dt
        p = domain.problem
        before = dict(p.linear_algebra)
        try:
            # a new problem (after remeshing) is assembled already
            domain.assemble_if_stale()
            result = p.solve()
        except ConvergenceError as err:
            state.total_iterations += err.result.iterations
            raise StepFailure(f"the augmented Lagrangian iteration did not converge ({err})") from None
        except FactorisationError as err:
            domain.operator_stale = True      # the failed factor must not be used by the retry
            raise StepFailure(str(err)) from None
        if not np.all(np.isfinite(p.u.x.array)) or not np.all(np.isfinite(p.p.x.array)):
            state.total_iterations += result.iterations
            raise StepFailure("NaN or inf in the velocity or pressure")
        state.t = t_end
        state.total_iterations += result.iterations
        linear_solves = tuple(p.linear_algebra[k] - before[k] for k in ("factorisations", "back_substitutions"))
        # the budget's rates and E_k on the step's own mesh, before the move and a remesh change them
        powers, solved_kinetic_energy = domain.step_rates(dt), domain.kinetic_energy()
        p.accept_step()
        self._take_due_snapshots()
        if abs(t_end - step_end) < 1e-9 * s.dt and self._is_last_step():
            # the final state, before the mesh moves (a remesh would leave
            # the derived fields of the new problem unsolved)
            state.final_snapshot = self.snapshot()
        remeshed = self._move_mesh(dt)
        values = self._record(result, remeshed, dt, linear_solves, powers, solved_kinetic_energy)
        if values["front_position"] >= s.bed_length - s.h_min:
            self._fail(f"the front (x_f = {values['front_position']:.4f} m) reached the end of the bed "
                       f"(bed_length = {s.bed_length} m); lengthen the bed")
        if values["max_speed"] > 10 * s.rest_speed:
            state.flow_started = True
        if self.progress:
            self.progress(values)
        return values

    def _move_mesh(self, dt, budget=None):
        """Move the mesh with the material; remesh on degraded quality or on cadence; True if remeshed.

        An invalid move gets the remedies of :mod:`solver.collapse.recovery`
        within ``budget`` (default: the recovery's for one move).
        """
        s = self.scenario
        budget = self.recovery.move_budget() if budget is None else budget
        move = self.domain.trial_move(dt, self.t)
        if move.valid:
            self.domain.accept(move)
            # an overhang whose gap to the bed is below h_min lands at once (solver.mesh.landing): on this
            # mesh if it can, else by a remesh (triangles a landing stretches are judged by the next move)
            landing = self.domain.land_in_place(self.t)
            if landing is not None:
                self.recovery.landed(landing)
            if (landing is None or move.quality.min() < s.remesh_quality
                    or (s.remesh_every and self.k % s.remesh_every == 0)):
                self.remesh()
                return True
            return False
        # remesh the current (valid) domain, then move the new mesh
        self.remesh()
        move = self.domain.trial_move(dt, self.t)
        if move.valid:
            self.domain.accept(move)
            return True
        remedy = self.recovery.remedy_for_invalid_move(
            move, dt, budget, touchdown=not len(move.crossings) and self.domain.is_touchdown(move))
        if remedy is Remedy.TOUCHDOWN:
            # free-surface material lands on the bed (or the wall) and
            # flattens the triangles under it: remesh the moved domain,
            # whose boundary runs straight along the bed (see
            # domain.close_notches); the fields come from the valid mesh before
            # the move (a flattened cell cannot be evaluated)
            self.remesh(moved=move.positions)
            self.recovery.applied(Remedy.TOUCHDOWN)
            return True
        if remedy is Remedy.FOLD_CUT:
            cut = self.domain.fold_cut(move, self.t)
            if cut is None:
                raise self.recovery.move_exhausted(move, dt, budget)
            self.remesh(drop=cut.nodes)
            self.recovery.fold_cut(cut.area_change)
            return self._move_mesh(dt, budget.after_fold_cut())
        # move half-way, remesh there, and move on with the transferred velocity
        self.recovery.applied(Remedy.SPLIT_MOVE)
        self._move_mesh(dt / 2, budget.after_split())
        self.remesh()
        self._move_mesh(dt / 2, budget.after_split())
        return True

    def _is_last_step(self):
        """True if :meth:`run` stops after this step (t_max reached, or the whole mass at rest)."""
        s = self.scenario
        speed = float(np.linalg.norm(self.problem.u.x.array.reshape(-1, 2), axis=1).max())
        started = self.state.flow_started or speed > 10 * s.rest_speed
        return self.t >= s.t_max - 0.5 * s.dt or (started and speed < s.rest_speed)

    def at_rest(self):
        return self.state.flow_started and self.series["max_speed"][-1] < self.scenario.rest_speed

    def run(self):
        """Step until rest or t_max; return a :class:`CollapseResult`."""
        s = self.scenario
        reason = f"t_max = {s.t_max} s reached"
        while self.t < s.t_max - 0.5 * s.dt:
            self.step()
            if self.at_rest():
                reason = f"at rest (max |u| < {s.rest_speed} m/s)"
                break
            if self.checkpointer.due():
                self.write_checkpoint(self.checkpointer.path)
        self.snapshots.append(self.state.final_snapshot or self.snapshot())
        return self._result(self.snapshots, reason)

    def _result(self, snapshots, stop_reason):
        return CollapseResult(self.scenario, {k: np.asarray(v) for k, v in self.series.items()}, snapshots,
                              self.metrics(), stop_reason, self.area0)

    def partial_result(self, cause):
        """The run up to a failure: the time series so far, the snapshots taken and the current state.

        ``stop_reason`` is ``"failed: <cause>"``; ``None`` if no step was completed.
        """
        if not self.series["time"]:
            return None
        return self._result(self.snapshots + [self.snapshot()], f"failed: {cause}")

    # ------------------------------------------------------------ checkpoints
    def write_checkpoint(self, path):
        """Write the whole state of the run to ``path`` (atomically); False if the domain has no mesh source
        (:mod:`solver.collapse.checkpoint`)."""
        return self.checkpointer.write(path, self.scenario, self.state, self.domain.saved(),
                                       time.perf_counter() - self._wall_start)

    @classmethod
    def from_checkpoint(cls, path, scenario: Scenario, progress=None, checkpoint_interval=300.0):
        """The run saved in ``path`` by :meth:`write_checkpoint`, ready to go on (and to checkpoint to ``path``).

        Raises :class:`CheckpointError` if the file is unreadable, of another
        format version, or of a scenario with other settings.
        """
        saved = Checkpointer.read(path, scenario)
        run = cls.__new__(cls)
        run._start(scenario, progress, path, checkpoint_interval, saved.state)
        # the problem as it was built (time, dt, node positions), then its state on the current positions
        source = generation.MeshSource(**saved.domain.mesh_source)
        try:
            run._build_domain(*generation.mesh_from_source(source), source=source, built_at=saved.domain.built_at)
        except (RuntimeError, ValueError, IndexError) as err:   # a mesh DOLFINx or the domain cannot take
            raise CheckpointError(path, None, f"its mesh cannot be rebuilt ({type(err).__name__}: {err})") from None
        check_same_shapes(path, saved.domain.positions, run.domain.mesh.geometry.x, "domain.positions")
        check_same_shapes(path, saved.domain.material_coordinates, run.domain.material_coordinates.x.array,
                          "domain.material_coordinates")
        check_same_shapes(path, saved.domain.problem_state, run.problem.state_template(), "domain.problem_state",
                          run.problem.OPTIONAL_STATE)
        facets, gate = run.domain.mesh.topology.index_map(1).size_local, saved.domain.gate_facets
        if len(gate) and not 0 <= gate.min() <= gate.max() < facets:
            raise CheckpointError(f"{path}: domain.gate_facets", gate.tolist()[:4], f"must be facet indices < {facets}")
        run.domain.restore(saved.domain)
        run.state.events["restarts"] += 1
        run._wall_start = time.perf_counter() - saved.elapsed
        return run


def next_step_multiple(scenario, n, speed, last_multiple, until=None):
    """m of the step m dt from time n dt: 1 for a fixed dt; else the largest power of two with m dt <= dt_max,
    m dt ``speed`` <= courant h_min, m at most twice ``last_multiple`` and the step ending by t_max and by
    ``until`` (s; both rounded to the grid of dt)."""
    s = scenario
    if s.dt_control == "fixed":
        return 1
    limit = min(s.dt_max, s.courant * s.h_min / speed if speed > 0 else s.dt_max, 2 * last_multiple * s.dt)
    end = s.t_max if until is None else min(until, s.t_max)
    remaining = max(1, int(round(end / s.dt)) - n)
    m = 1
    while 2 * m * s.dt <= limit * (1 + 1e-12) and 2 * m <= remaining:
        m *= 2
    return m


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
                log(f"[{scenario.name}] ignoring the checkpoint, starting afresh: {err}")
    return CollapseSimulation(scenario, progress, initial_mesh=initial_mesh, checkpoint_path=checkpoint_path,
                              checkpoint_interval=checkpoint_interval)


def remove_checkpoint(path):
    if path and os.path.exists(path):
        os.remove(path)


def run_collapse(scenario: Scenario, progress=None) -> CollapseResult:
    """Run one scenario from release to rest (or t_max)."""
    return CollapseSimulation(scenario, progress).run()

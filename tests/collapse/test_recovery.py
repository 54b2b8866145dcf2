"""Recovery remedies: a failed solve retried, a move split, a boundary fold cut; an unrecoverable step named."""
import numpy as np
import pytest

from coarse_collapse import COARSE, assert_same_run
from solver.collapse import recovery
from solver.collapse.domain import MaterialDomain
from solver.mesh import geometry
from solver.mesh.tags import FREE_SURFACE
from solver.collapse.simulation import CollapseSimulation, SimulationError
from solver.alg.operator import Step1Operator
from solver.errors import ConvergenceError, FactorisationError
from solver.collapse.recovery import RETRY_NORMAL_STRESS_RELAXATION
from solver.collapse.scenario import Scenario
from solver.alg.problem import ViscoplasticProblem


def failing_solve(step, before, discarded, omegas=None):
    """A ViscoplasticProblem.solve that fails at ``step`` whenever it is tried with the full dt (on the mesh
    of the step and on the fresh one), before or after solving (iterations of those solves in ``discarded``;
    ``(step, dt, omega_n)`` of every solve in ``omegas``)."""
    real = ViscoplasticProblem.solve

    def solve(problem, simulation):
        if omegas is not None:
            omegas.append((simulation.k, problem.dt, problem.normal_stress_relaxation.omega_n()))
        if simulation.k == step and problem.dt == simulation.scenario.dt:
            result = None if before else real(problem)
            discarded.append(result.iterations if result else 0)
            raise ConvergenceError("forced failure", result or type("R", (), {"iterations": 0})())
        return real(problem)
    return solve


def run_with_failure(monkeypatch, before):
    sim = CollapseSimulation(Scenario(**COARSE))
    discarded, omegas = [], []
    solve = failing_solve(5, before, discarded, omegas)
    monkeypatch.setattr(ViscoplasticProblem, "solve", lambda problem: solve(problem, sim))
    result = sim.run()
    # every problem of the run reads omega_n from the recovery policy: the relaxed normal stress
    # (RETRY_NORMAL_STRESS_RELAXATION = 0.3) for the failed step's retries only, then the paper's scheme
    assert sim.problem.normal_stress_relaxation is sim.recovery and sim.recovery.omega_n() == 1.0
    at_step = {k: [omega for step, _, omega in omegas if step == k] for k in (4, 5, 6)}
    assert at_step[4] == [1.0] and at_step[6] == [1.0]
    assert at_step[5][0] == 1.0 and len(at_step[5]) == 4 and set(at_step[5][1:]) == {RETRY_NORMAL_STRESS_RELAXATION}
    return result, discarded


@pytest.mark.verification
def test_a_failed_solve_is_retried_on_a_fresh_mesh_then_as_two_half_steps_from_the_state_it_started_from(
        monkeypatch):
    untouched, none = run_with_failure(monkeypatch, before=True)
    # the failing attempts have changed the state: it must be restored
    modified, discarded = run_with_failure(monkeypatch, before=False)
    assert none == [0, 0] and len(discarded) == 2 and min(discarded) >= COARSE["min_iterations"]
    counted = dict(modified.metrics, total_iterations=modified.metrics["total_iterations"] - sum(discarded))
    assert_same_run(untouched.time_series, untouched.metrics, modified.time_series, counted)
    ts = untouched.time_series
    dt = COARSE["dt"]
    assert untouched.metrics["relaxed_retries"] == 1 and untouched.metrics["time_step_cuts"] == 1
    assert untouched.metrics["steps"] == 60
    assert np.allclose(ts["time"][3:6], [4 * dt, 4.5 * dt, 5 * dt], rtol=0, atol=1e-15)
    assert np.allclose(ts["dt"][3:6], [dt, dt / 2, dt / 2])
    assert len(ts["time"]) == 61 and ts["time"][-1] == pytest.approx(COARSE["t_max"], abs=1e-12)
    assert abs(untouched.metrics["mass_drift"]) < 1e-3


@pytest.mark.verification
def test_a_step_whose_operator_cannot_be_factorised_is_retried_not_fatal(monkeypatch):
    """MUMPS failing on the step-1 operator (measured: INFOG(1) = -9, then -10, under mu_b = 4.8 on 6.6 mm at
    t = 0.118 s) is a failed step with the remedies of a failed solve, not an exception out of the run."""
    sim = CollapseSimulation(Scenario(**COARSE))
    real, failed = Step1Operator.assemble_and_factorise, []

    def factorise(operator):
        if sim.k == 5 and not failed:
            failed.append(sim.k)
            raise FactorisationError("MUMPS could not factorise the step-1 operator: INFOG(1) = -10 (forced)")
        return real(operator)
    monkeypatch.setattr(Step1Operator, "assemble_and_factorise", factorise)
    result = sim.run()
    assert failed == [5] and result.metrics["relaxed_retries"] == 1
    assert result.time_series["time"][-1] == pytest.approx(COARSE["t_max"], abs=1e-12)
    always = CollapseSimulation(Scenario(**COARSE))
    monkeypatch.setattr(Step1Operator, "assemble_and_factorise",
                        lambda operator: (_ for _ in ()).throw(FactorisationError("INFOG(1) = -10 (forced)"))
                        if always.k >= 3 else real(operator))
    with pytest.raises(SimulationError, match=r"step 3, t = 0\.0040 s: INFOG\(1\) = -10 \(forced\)"):
        always.run()


@pytest.mark.verification
def test_an_unrecoverable_solve_stops_naming_scenario_step_time_and_remedy():
    sim = CollapseSimulation(Scenario(**{**COARSE, "residual_tol": 1e-14, "min_iterations": 2, "max_iterations": 2},
                                      name="stuck"))
    with pytest.raises(SimulationError) as err:
        sim.run()
    message = str(err.value)
    assert "scenario 'stuck', step 1, t = 0.0000 s" in message
    assert "did not converge" in message and "after a relaxed retry on a fresh mesh and cutting the time step 3 times to dt = 0.00025 s" in message
    events = sim.run_events()
    assert events["relaxed_retries"] == 1 and events["time_step_cuts"] == 3 and sim.partial_result("x") is None


def forced_inversion(monkeypatch, sim, step, full_step_only):
    """Make every trial move of ``step`` (only those of the full dt if ``full_step_only``) invert one
    interior triangle (none of its vertices on the bed or the wall: no touchdown)."""
    real = MaterialDomain.trial_move

    def trial(domain, dt, t):
        move = real(domain, dt, t)
        if sim.k != step or (full_step_only and dt < sim.scenario.dt * (1 - 1e-9)):
            return move
        x = move.positions[geometry.cell_nodes(domain.mesh)]
        interior = np.flatnonzero((x[:, :, 0] > 0.05).all(axis=1) & (x[:, :, 1] > 0.02).all(axis=1))
        quality = move.quality.copy()
        quality[interior[0]] = -1.0
        return move._replace(quality=quality)
    monkeypatch.setattr(MaterialDomain, "trial_move", trial)


@pytest.mark.verification
def test_triangles_inverting_within_a_step_are_recovered_by_splitting_the_move(monkeypatch):
    """A move that inverts a triangle even on a fresh mesh is made as two half moves with a remesh between.

    The event is forced (a triangle of the full move of step 10 reported inverted): the real ones depend
    on round-off (mu(I) with 4 ms steps on 6.6 mm inverted a front triangle at t = 0.176 s with the local
    step at the vertices, at 0.148 s at the Gauss points, and since the secant step of the Coulomb
    threshold at neither).  After the split step the front is within 0.5 mm of the same run's without the
    split (measured: 0.26 mm), and the mass within 2e-3 (0.12 %, with two more remeshes).  Later the
    runs differ by more: on this 2-4 cm mesh any extra remesh changes the final runout by millimetres
    (one extra remesh after step 10 without a split: 0.0406 against 0.0488 m)."""
    plain = CollapseSimulation(Scenario(**COARSE)).run()
    sim = CollapseSimulation(Scenario(**COARSE))
    forced_inversion(monkeypatch, sim, step=10, full_step_only=True)
    result = sim.run()
    assert result.metrics["split_moves"] == 1 and plain.metrics["split_moves"] == 0
    assert result.metrics["end_time"] == pytest.approx(COARSE["t_max"], abs=1e-12)
    front, plain_front = result.time_series["front_position"][10], plain.time_series["front_position"][10]
    assert front == pytest.approx(plain_front, abs=5e-4)
    assert abs(result.metrics["max_mass_deviation"]) < 2e-3
    assert np.all(np.isfinite(result.time_series["max_speed"]))


@pytest.mark.verification
def test_a_move_that_inverts_at_every_split_stops_naming_step_time_and_remedies(monkeypatch):
    monkeypatch.setattr(recovery, "MAX_FOLD_CUTS", 0)
    sim = CollapseSimulation(Scenario(**COARSE))
    forced_inversion(monkeypatch, sim, step=10, full_step_only=False)
    with pytest.raises(SimulationError, match=r"step 10, t = 0\.0200 s: 1 triangles invert within one move .* "
                                              r"after splitting the move 3 times and cutting 0 boundary folds"):
        sim.run()


@pytest.mark.verification
def test_a_boundary_fold_below_the_mesh_size_is_cut_and_the_run_goes_on(monkeypatch):
    """A triangle whose three vertices are on the boundary and that inverts at every split of the move is
    a fold: its free-surface corner is left out (the cut that changes the area least), the domain is
    remeshed and the run goes on.

    The event is forced (in the first step from step 10 of the coarse mu(I) collapse, run to 0.2 s, with
    a triangle of three boundary vertices, one of them between two free-surface segments and at most one
    on the bed or the wall: that triangle reported inverted until a fold is cut): the real ones depended on round-off.  Without the landing,
    mu(I) on an adhering bed on 6.6 mm folded a tongue at its stuck front in the step to t = 0.213 s, or
    0.228 s, and with a change of round-off only it crashed at 0.197 s instead (the boundary polygon not
    simple); with the landing the front does not fold."""
    longer = dict(COARSE, t_max=0.2)
    sim = CollapseSimulation(Scenario(**longer))
    real = MaterialDomain.trial_move
    forced = []

    def trial(domain, dt, t):
        move = real(domain, dt, t)
        if sim.k < 10 or sim.run_events()["fold_cuts"] > 0:
            return move
        loop = domain.boundary_loop
        free = domain.segment_kinds(domain.mesh.geometry.x[loop, :2], t) == FREE_SURFACE
        droppable = set(loop[free & np.roll(free, 1)].tolist())
        nodes = geometry.cell_nodes(domain.mesh)
        x = domain.mesh.geometry.x
        on_contact = (x[:, 1] <= domain.tolerance) | (x[:, 0] <= domain.tolerance)
        # three boundary vertices, one of them droppable, and not a touchdown (two on the bed or the wall)
        corner = [c for c in np.flatnonzero(np.isin(nodes, loop).all(axis=1))
                  if droppable & set(nodes[c].tolist()) and on_contact[nodes[c]].sum() < 2]
        if not corner:
            return move
        quality = move.quality.copy()
        quality[corner[0]] = -1.0
        forced.append(sim.k)
        return move._replace(quality=quality)
    monkeypatch.setattr(MaterialDomain, "trial_move", trial)
    result = sim.run()
    assert result.metrics["fold_cuts"] == 1 and result.metrics["split_moves"] == recovery.MAX_MOVE_SPLITS
    assert len(set(forced)) == 1      # one step (measured: step 49, the first with such a triangle)
    # the cut changes the area by the triangle of the corner it leaves out
    assert 0 < abs(result.metrics["fold_cut_area"]) < 1e-4
    assert abs(result.metrics["max_mass_deviation"]) < 2e-3
    assert result.time_series["time"][-1] == pytest.approx(longer["t_max"], abs=1e-12)
    assert len(geometry.crossing_segments(sim.mesh.geometry.x[sim.domain.boundary_loop, :2])) == 0


@pytest.mark.verification
def test_a_free_surface_sliding_over_itself_is_cut_although_no_triangle_inverts(monkeypatch):
    """Two free-surface segments that meet while every triangle keeps its orientation (a film sliding over
    itself: only the boundary shows it) get the fold cut once the splits are used up.

    The event is forced (from step 100 of the coarse mu(I) collapse on an adhering bed, two segments of the
    upper free surface two apart are reported crossing until a fold is cut): the real ones depended on
    round-off (a folded film 2-3 mm thick near the stuck front on 1.32 cm, at 0.370 s with the local step at
    the vertices, once at 0.225 s at the Gauss points) and the landing of the front no longer makes them."""
    hard = Scenario(law="mu_i", bed="adherence", h_min=0.0132, h_max=0.04, dt=0.001, dt_control="fixed", t_max=0.12,
                    bed_length=2.0, snapshot_times=[])
    sim = CollapseSimulation(hard)
    calls = []
    real_trial, real_cut = MaterialDomain.trial_move, MaterialDomain.fold_cut

    def trial(domain, dt, t):
        move = real_trial(domain, dt, t)
        if sim.k < 100 or calls:
            return move
        loop = domain.boundary_loop
        x = move.positions[loop]
        free = domain.segment_kinds(domain.mesh.geometry.x[loop, :2], t) == FREE_SURFACE
        upper = np.flatnonzero(free & np.roll(free, -1) & np.roll(free, -2) & (x[:, 1] > 0.08) & (x[:, 0] > 0.05))
        return move._replace(crossings=np.array([[upper[0], upper[0] + 2]]))

    def record(self, move, t):
        calls.append((t, float(move.quality.min()), len(move.crossings)))
        return real_cut(self, move, t)
    monkeypatch.setattr(MaterialDomain, "trial_move", trial)
    monkeypatch.setattr(MaterialDomain, "fold_cut", record)
    result = sim.run()
    assert len(calls) == 1 and calls[0][1] > 0 and calls[0][2] == 1, calls
    assert result.metrics["fold_cuts"] == 1 and result.metrics["split_moves"] == recovery.MAX_MOVE_SPLITS
    # one vertex of the upper surface left out (measured: -0.48 mm^2 of the 0.028 m^2 column; mass 2e-5)
    assert abs(result.metrics["fold_cut_area"]) < 2e-6
    assert abs(result.metrics["max_mass_deviation"]) < 1e-4
    assert result.time_series["time"][-1] == pytest.approx(0.12, abs=1e-12)
    loop = sim.domain.boundary_loop
    assert len(geometry.crossing_segments(sim.mesh.geometry.x[loop, :2])) == 0

"""Collapse solver on coarse meshes and short times (issue: granular column collapse in time)."""
import numpy as np
import pytest

from solver import ParameterError
from solver.mesh import geometry
from solver.collapse.simulation import CollapseSimulation, SimulationError
from solver.mesh.tags import BED
from solver.collapse.scenario import Scenario

pytestmark = pytest.mark.verification

COARSE = dict(law="constant", eta=1.0, h_min=0.01, h_max=0.02, dt=2e-3, snapshot_times=())


@pytest.fixture(scope="module")
def early_collapse():
    """20 steps (t = 0.04 s) of the coarse constant-eta collapse with the gate, remeshing every 5."""
    sim = CollapseSimulation(Scenario(t_max=0.04, remesh_every=5, **COARSE))
    for _ in range(20):
        sim.step()
    return sim


def test_gate_allows_no_penetration_above_its_edge(early_collapse):
    sim = early_collapse
    s, x = sim.scenario, sim.mesh.geometry.x[:, :2]
    y_gate = s.gate_speed * sim.t
    assert y_gate == pytest.approx(0.092, rel=1e-12)
    # vertices on the column face above the gate edge never crossed x = r0 ...
    face = np.abs(x[:, 0] - s.r0) < 1e-9
    assert np.all(x[x[:, 1] > y_gate + s.h_min, 0] <= s.r0 + 1e-12)
    assert np.any(face & (x[:, 1] > y_gate))
    # ... while material has left the column below it
    assert x[:, 0].max() > s.r0 + 1e-3
    assert x[x[:, 0] > s.r0 + 1e-6, 1].max() < y_gate


def test_area_is_conserved_through_remeshes(early_collapse):
    sim = early_collapse
    area = np.asarray(sim.series["area"])
    assert sim.remesh_count >= 4
    # paper: < 0.8 % over the whole run; here < 0.05 % after 4 remeshes
    assert np.abs(area / sim.area0 - 1).max() < 5e-4


def test_no_nan_in_series_and_snapshot(early_collapse):
    snap = early_collapse.snapshot()
    for name, values in early_collapse.series.items():
        assert np.all(np.isfinite(values)), name
    for name, values in {**snap.node_fields, **snap.cell_fields}.items():
        assert np.all(np.isfinite(values)) or name == "inertial_number", name
    assert np.all(np.isfinite(snap.node_fields["velocity_x"]))
    assert snap.surface_h.max() == pytest.approx(0.14, abs=0.002)


def test_field_transfer_is_exact_for_linear_fields():
    sim = CollapseSimulation(Scenario(t_max=0.1, gate=False, **COARSE))
    p = sim.problem
    linear = lambda x: np.stack([0.3 + 2.0 * x[0] - 1.0 * x[1], -0.1 + 0.5 * x[0] + 3.0 * x[1]])  # noqa: E731
    p.u.interpolate(linear)
    p.sigma_dev.interpolate(lambda x: np.stack([10 * x[0], -10 * x[0], 5 + 7 * x[1]]))
    bed_xy = p.coulomb_state()[BED].xy
    p.set_coulomb_state(BED, 100.0 - 50.0 * bed_xy[:, 0], 0.01 * bed_xy[:, 0])
    sim.material_coordinates.interpolate(lambda x: x[:2] * 2.0)
    old_cells = len(geometry.cell_nodes(sim.mesh))
    sim.remesh()
    p = sim.problem
    assert len(geometry.cell_nodes(sim.mesh)) != old_cells or sim.remesh_count == 1
    xy = p.V.tabulate_dof_coordinates()
    np.testing.assert_allclose(p.u.x.array.reshape(-1, 2), linear(xy.T).T, atol=1e-12)
    xq = p.Q.tabulate_dof_coordinates()
    np.testing.assert_allclose(p.sigma_dev.x.array.reshape(-1, 3)[:, 2], 5 + 7 * xq[:, 1], atol=1e-11)
    bed = p.coulomb_state()[BED]
    np.testing.assert_allclose(bed.sigma_T, 100.0 - 50.0 * bed.xy[:, 0], atol=1e-10)
    X = sim.material_coordinates
    np.testing.assert_allclose(X.x.array.reshape(-1, 2),
                               2.0 * X.function_space.tabulate_dof_coordinates()[:, :2], atol=1e-12)
    assert sim.area() == pytest.approx(sim.area0, rel=1e-12)


@pytest.fixture(scope="module")
def deposit():
    """The coarse constant-eta collapse without gate, run to rest."""
    sim = CollapseSimulation(Scenario(t_max=1.5, gate=False, **COARSE))
    result = sim.run()
    return sim, result


def test_collapse_runs_to_rest_with_small_mass_drift(deposit):
    sim, result = deposit
    m = result.metrics
    assert result.stop_reason.startswith("at rest")
    assert abs(m["mass_drift"]) < 0.008                 # the paper's bound; measured 0.1-0.2 %
    assert 0.1 < m["runout"] < 0.4                      # m, from the gate position
    assert m["final_height"] <= sim.scenario.h0 + 1e-3
    assert 0.2 < m["front_stop_time"] <= m["end_time"] < 1.5


def test_resting_deposit_stays_at_rest(deposit):
    """Once at rest, the deposit stays: over 20 more steps the front moves slower than 2.5 mm/s (0.1 mm
    in 20 steps of 2 ms; the Courant control takes 4 ms steps here), each step solved in at most 20
    iterations (the residual rule; measured 8 per step).

    What remains is a creep of a few mm/s near the free surface, where
    p -> 0 and the P2/P1/DG1 discretisation holds a cohesionless slope only
    approximately: on a 10 deg heap (steady) it creeps at 44 / 12 / 4.8 mm/s
    for h = 2 / 1 / 0.5 cm, vanishing under refinement.
    """
    sim, _ = deposit
    front, start = sim.series["front_position"][-1], sim.t
    peak_energy = max(sim.series["kinetic_energy"])
    for _ in range(20):
        values = sim.step()
        assert values["max_speed"] < 2 * sim.scenario.rest_speed
        assert values["kinetic_energy"] < 1e-4 * peak_energy
        assert values["iterations"] <= 20
    assert abs(sim.series["front_position"][-1] - front) / (sim.t - start) < 2.5e-3     # m/s
    assert abs(sim.series["area"][-1] / sim.series["area"][-21] - 1) < 1e-5


def test_front_reaching_the_end_of_the_bed_stops_the_run():
    with pytest.raises(SimulationError, match=r"step \d+, t = .* reached the end of the bed"):
        sim = CollapseSimulation(Scenario(t_max=1.0, gate=False, bed_length=0.215, **COARSE))
        sim.run()


def test_a_front_rolling_over_an_adhering_bed_lands_ahead_of_its_contact_point_and_keeps_its_mass():
    # No slip at the bed: the contact point cannot move with the material; the front advances by material
    # overriding it and landing on the bed ahead of it (solver.mesh.landing): each overhang whose gap to the
    # bed is below h_min lands in the step it appears.  Measured on this coarse mesh with 2 ms steps to 0.4 s:
    # 136 vertices landed, 34 remeshes, mass drift +1e-6, the contact point from 0.200 to 0.439 m.  (Before the landing:
    # the run stopped at 0.260 s on a fold of the free surface behind the front, a free-surface vertex that
    # reached the bed stayed free until the next remesh, and the mass drift was -0.25 to -1.66 %.)
    landing = {**COARSE, "law": "mu_i", "dt": 2e-3}
    sim = CollapseSimulation(Scenario(t_max=0.4, gate=False, bed="adherence", **landing))
    contact, step = [], sim.step

    def step_and_record_the_contact_point():
        step()
        x = sim.domain.mesh.geometry.x
        contact.append(x[x[:, 1] <= sim.domain.tolerance, 0].max())

    sim.step = step_and_record_the_contact_point
    result = sim.run()
    assert result.metrics["end_time"] == pytest.approx(0.4)
    assert result.metrics["landings"] >= 50
    assert abs(result.metrics["mass_drift"]) < 1e-4
    # the contact point only moves forward, by 0.2 m in all
    assert np.all(np.diff(contact) >= -1e-9)
    assert contact[-1] - contact[0] > 0.2
    assert np.all(np.isfinite(result.snapshots[-1].node_fields["speed"]))
    # and the front falls behind that of the same run on a Coulomb bed (measured at 0.4 s: 0.2388 against
    # 0.2711 m, ratio 0.88; at 0.25 s the two are still within 0.5 %; for eta = 1 at paper resolution, to rest,
    # 0.82 before the landing)
    sliding = CollapseSimulation(Scenario(t_max=0.4, gate=False, **landing)).run()
    assert result.metrics["runout"] < 0.95 * sliding.metrics["runout"]


@pytest.mark.verification
def test_a_front_on_a_very_rough_bed_converges_every_step_without_a_remedy():
    """mu_b = 4.8 (the paper's Figure 17) with mu(I), 1.32-4 cm, 1 ms steps, to 0.15 s.  Before the secant
    step of the threshold (solver.alg.coulomb.threshold_normal_stress) the front node's normal stress
    cycled from step 106 (0.106 s) on, and step 108 failed after every remedy (the hard case
    mu_b4p8).  Now every step meets the residual rule: no retry, no cut, at most 300 iterations
    (measured: 2 054 iterations in the 150 steps, at most 58; before, step 106 ended unconverged at 1 000)."""
    rough = Scenario(law="mu_i", mu_b=4.8, h_min=0.0132, h_max=0.04, dt=1e-3, t_max=0.15, bed_length=2.0,
                     snapshot_times=[])
    result = CollapseSimulation(rough).run()
    assert result.metrics["end_time"] == pytest.approx(0.15)
    assert result.metrics["relaxed_retries"] == 0 and result.metrics["time_step_cuts"] == 0
    assert max(result.time_series["iterations"]) <= 300


def _resident_mb():
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) / 1024 for line in fh if line.startswith("VmRSS"))


def test_remeshing_frees_the_old_factorisation():
    # every remesh builds a new problem; before the old one's PETSc objects
    # were destroyed, each remesh kept its factorisation: 4.5 MB per remesh
    # on this mesh, 20 GB over the paper-resolution 16 deg mu(I) run
    sim = CollapseSimulation(Scenario(t_max=1.0, remesh_every=1, **COARSE))
    for _ in range(3):
        sim.step()
    start = _resident_mb()
    for _ in range(15):
        sim.step()
    assert sim.remesh_count >= 18
    assert _resident_mb() - start < 25.0


@pytest.mark.verification
def test_a_failed_run_is_archived_with_its_cause(tmp_path):
    """A sweep keeps a failing setting as a result: what was computed, stop_reason 'failed: <cause>'."""
    from solver.io.archive import open_result, write_result
    from solver.collapse.simulation import SimulationError

    s = Scenario(name="short_bed", law="constant", eta=1.0, h_min=0.02, h_max=0.04, dt=2e-3, t_max=0.5,
                 bed_length=0.23, snapshot_times=(0.02,))
    simulation = CollapseSimulation(s)
    with pytest.raises(SimulationError, match="reached the end of the bed") as failure:
        simulation.run()
    result = simulation.partial_result(str(failure.value))
    assert result.stop_reason.startswith("failed: scenario 'short_bed', step ")
    assert len(result.time_series["time"]) == simulation.k and len(result.snapshots) == 2
    write_result(result, str(tmp_path / "failed.nc"))
    ds = open_result(str(tmp_path / "failed.nc"))
    assert ds.attrs["stop_reason"] == result.stop_reason
    assert float(ds["front_position"][-1]) >= 0.23 - 0.02


@pytest.mark.verification
def test_courant_control_takes_doubling_steps_on_the_grid_of_dt():
    """dt_control courant: steps 2^j dt <= dt_max, at most doubling, Courant-limited, on the grid, fewer than fixed."""
    s = Scenario(law="constant", eta=1.0, h_min=0.02, h_max=0.04, dt=1e-3, min_iterations=20, t_max=0.3,
                 snapshot_times=(0.05, 0.25), dt_control="courant", courant=0.25, dt_max=0.004)
    result = CollapseSimulation(s).run()
    ts = result.time_series
    multiples = ts["dt"] / s.dt
    assert np.allclose(multiples, np.round(multiples)) and set(np.round(multiples)) <= {1, 2, 4}
    assert np.all(multiples[1:] <= 2 * multiples[:-1] + 1e-9)
    grid = ts["time"] / s.dt
    assert np.allclose(grid, np.round(grid), atol=1e-6) and ts["time"][-1] == pytest.approx(s.t_max)
    speed = np.maximum(ts["max_speed"][:-1], np.where(ts["time"][:-1] < s.gate_lift_time - s.dt, s.gate_speed, 0))
    bigger = multiples[1:] > 1
    assert np.all(ts["dt"][1:][bigger] * speed[bigger] <= s.courant * s.h_min * (1 + 1e-9))
    assert ts["dt"][0] == pytest.approx(2e-3)        # the gate speed limits the first step: 0.25 x 2 cm / 2.3 m/s
    assert result.metrics["steps"] == len(ts["time"]) < 0.5 * s.t_max / s.dt
    # a step ends at each snapshot time (on the grid of dt), not up to a step after it
    assert [snap.time for snap in result.snapshots][:2] == pytest.approx([0.05, 0.25], abs=1e-9)
    with pytest.raises(ParameterError, match=r"dt_max = 0.0005: must be >= dt = 0.001 s"):
        Scenario(dt_control="courant", dt_max=5e-4)
    with pytest.raises(ParameterError, match=r"dt_control = 'cfl': must be one of \('fixed', 'courant'\)"):
        Scenario(dt_control="cfl")

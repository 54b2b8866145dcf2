"""Reliability: recovery remedies, checkpoint and restart after SIGKILL, determinism, bad input at every entry point."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from solver.collapse import recovery
from solver.collapse import simulation as collapse
from solver.collapse.domain import MaterialDomain
from solver.mesh import geometry
from solver.mesh import generation
from solver.mesh.tags import FREE_SURFACE
from solver.io.archive import open_result, write_result
from solver.collapse.simulation import CheckpointError, CollapseSimulation, SimulationError
from solver.errors import ConvergenceError, ParameterError
from solver.collapse.scenario import Scenario
from solver.alg.problem import AlgorithmSettings, ViscoplasticProblem

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIMULATE = os.path.join(ROOT, "workflow", "scripts", "simulate_collapse.py")
#: a coarse mu(I) collapse: 60 steps of 2 ms, three remeshes, about 2 s
COARSE = dict(law="mu_i", h_min=0.02, h_max=0.04, dt=0.002, min_iterations=20, t_max=0.12, snapshot_times=[0.05])
#: quantities that differ between identical runs (wall-clock time and the restart count)
NOT_COMPARED = {"wall_time", "factorisation_time", "back_substitution_time", "cost_floor_ratio", "restarts"}


def assert_same_run(a_series, a_metrics, b_series, b_metrics):
    for name, values in a_series.items():
        if name != "wall_time":
            assert np.array_equal(np.asarray(values), np.asarray(b_series[name])), name
    for name, value in a_metrics.items():
        if name not in NOT_COMPARED:
            assert value == b_metrics[name], name


@pytest.fixture(scope="module")
def coarse_run():
    return CollapseSimulation(Scenario(**COARSE)).run()


# ------------------------------------------------------------------ determinism and checkpoints
@pytest.mark.verification
def test_the_same_scenario_twice_gives_identical_results(coarse_run):
    again = CollapseSimulation(Scenario(**COARSE)).run()
    assert_same_run(coarse_run.time_series, coarse_run.metrics, again.time_series, again.metrics)
    assert coarse_run.metrics["remeshes"] == 3


@pytest.mark.verification
def test_a_run_continued_from_a_checkpoint_ends_as_the_uninterrupted_run(coarse_run, tmp_path):
    path = str(tmp_path / "run.ckpt")
    sim = CollapseSimulation(Scenario(**COARSE))
    for _ in range(31):     # past the remesh of step 25: the mesh has moved since it was made
        sim.step()
    assert sim.write_checkpoint(path) and not os.path.exists(path + ".part")
    del sim
    resumed = CollapseSimulation.from_checkpoint(path, Scenario(**COARSE))
    assert (resumed.k, resumed.remesh_count) == (31, 1)
    result = resumed.run()
    assert_same_run(coarse_run.time_series, coarse_run.metrics, result.time_series, result.metrics)
    assert result.metrics["restarts"] == 1
    assert [s.time for s in result.snapshots] == [s.time for s in coarse_run.snapshots]


@pytest.mark.unit
def test_a_checkpoint_of_other_settings_or_a_damaged_one_is_refused(tmp_path):
    path = str(tmp_path / "run.ckpt")
    scenario = Scenario(**COARSE)
    # a run given a ready DOLFINx mesh has no mesh source to rebuild it from until its first remesh
    sim = CollapseSimulation(scenario, initial_mesh=collapse.initial_column_mesh(scenario))
    sim.step()
    assert not sim.write_checkpoint(path) and not os.path.exists(path)
    sim.remesh()
    assert sim.write_checkpoint(path)
    with pytest.raises(CheckpointError, match=r"\['dt'\]: the checkpoint is of a scenario with other settings"):
        CollapseSimulation.from_checkpoint(path, Scenario(**{**COARSE, "dt": 0.001}))
    data = open(path, "rb").read()
    with open(path, "wb") as fh:
        fh.write(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        CollapseSimulation.from_checkpoint(path, Scenario(**COARSE))


def simulate(*args, **kwargs):
    return subprocess.Popen([sys.executable, SIMULATE, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, **kwargs)


@pytest.mark.verification
def test_a_run_killed_by_sigkill_resumes_and_ends_with_the_same_metrics(tmp_path):
    scenario = json.dumps({**COARSE, "t_max": 0.4, "snapshot_times": [0.1, 0.3], "name": "killed"})
    reference = tmp_path / "reference.nc"
    done = simulate("--scenario-json", scenario, "--out", str(reference))
    _, err = done.communicate(timeout=600)
    assert done.returncode == 0, err[-2000:]

    out, checkpoint = tmp_path / "killed.nc", tmp_path / "killed.ckpt"
    args = ("--scenario-json", scenario, "--out", str(out), "--checkpoint", str(checkpoint),
            "--checkpoint-every", "0")
    job = simulate(*args)
    deadline = time.time() + 600
    while not checkpoint.exists() and time.time() < deadline and job.poll() is None:
        time.sleep(0.05)
    time.sleep(1.0)
    job.send_signal(signal.SIGKILL)
    job.communicate(timeout=60)
    assert job.returncode == -signal.SIGKILL
    assert checkpoint.exists() and not out.exists(), "the run must be killed midway (lengthen t_max)"

    again = simulate(*args)
    _, err = again.communicate(timeout=600)
    assert again.returncode == 0, err[-2000:]
    assert "resumed from" in err and not checkpoint.exists()
    a, b = open_result(str(reference)), open_result(str(out))
    assert int(b["restarts"]) == 1 and int(a["restarts"]) == 0
    assert int(b["steps"]) == 200
    series = [name for name in a.data_vars if a[name].dims == ("time",)]
    assert_same_run({n: a[n].values for n in series}, {n: float(a[n]) for n in ("runout", "final_height",
                                                                              "front_stop_time", "mass_drift")},
                    {n: b[n].values for n in series}, {n: float(b[n]) for n in ("runout", "final_height",
                                                                              "front_stop_time", "mass_drift")})
    assert np.array_equal(a["surface_height"].values, b["surface_height"].values)


@pytest.mark.verification
def test_the_script_ignores_a_checkpoint_of_other_settings_and_starts_afresh(tmp_path):
    checkpoint = str(tmp_path / "run.ckpt")
    sim = CollapseSimulation(Scenario(**{**COARSE, "dt": 0.001}))
    sim.step()
    sim.write_checkpoint(checkpoint)
    out = tmp_path / "run.nc"
    job = simulate("--scenario-json", json.dumps({**COARSE, "t_max": 0.02, "snapshot_times": []}), "--out", str(out),
                   "--checkpoint", checkpoint)
    _, err = job.communicate(timeout=600)
    assert job.returncode == 0, err[-2000:]
    assert "ignoring the checkpoint" in err
    assert "['dt', 'snapshot_times', 't_max']: the checkpoint is of a scenario" in err
    assert int(open_result(str(out))["steps"]) == 10 and not os.path.exists(checkpoint)


# ------------------------------------------------------------------ recovery
def failing_solve(step, before, discarded):
    """A ViscoplasticProblem.solve that fails at ``step`` whenever it is tried with the full dt (on the mesh
    of the step and on the fresh one), before or after solving (iterations of those solves in ``discarded``)."""
    real = ViscoplasticProblem.solve

    def solve(problem, simulation):
        if simulation.k == step and problem.dt == simulation.scenario.dt:
            result = None if before else real(problem)
            discarded.append(result.iterations if result else 0)
            raise ConvergenceError("forced failure", result or type("R", (), {"iterations": 0})())
        return real(problem)
    return solve


def run_with_failure(monkeypatch, before):
    sim = CollapseSimulation(Scenario(**COARSE))
    discarded = []
    solve = failing_solve(5, before, discarded)
    monkeypatch.setattr(ViscoplasticProblem, "solve", lambda problem: solve(problem, sim))
    result = sim.run()
    # the relaxed normal stress is for the failed step only: the run goes on with the paper's scheme
    assert sim.problem.settings.normal_stress_relaxation == 1.0 and sim.recovery.normal_stress_relaxation == 1.0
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
def test_an_unrecoverable_solve_stops_naming_scenario_step_time_and_remedy():
    sim = CollapseSimulation(Scenario(**{**COARSE, "tol": 1e-14, "min_iterations": 2, "max_iterations": 2},
                                      name="stuck"))
    with pytest.raises(SimulationError) as err:
        sim.run()
    message = str(err.value)
    assert "scenario 'stuck', step 1, t = 0.0000 s" in message
    assert "did not converge" in message and "after a relaxed retry on a fresh mesh and cutting the time step 3 times to dt = 0.00025 s" in message
    assert sim.relaxed_retries == 1 and sim.time_step_cuts == 3 and sim.partial_result("x") is None


@pytest.mark.verification
def test_triangles_inverting_within_a_step_are_recovered_by_splitting_the_move(monkeypatch):
    # mu(I) with 4 ms steps on a 6.6 mm mesh: the front flattens a triangle within one step at t = 0.176 s
    hard = Scenario(law="mu_i", h_min=0.0066, h_max=0.02, dt=0.004, t_max=0.18, snapshot_times=[])
    result = CollapseSimulation(hard).run()
    assert result.metrics["split_moves"] >= 1
    assert abs(result.metrics["max_mass_deviation"]) < 2e-3
    assert np.all(np.isfinite(result.time_series["max_speed"]))
    monkeypatch.setattr(recovery, "MAX_MOVE_SPLITS", 0)
    monkeypatch.setattr(recovery, "MAX_FOLD_CUTS", 0)
    with pytest.raises(SimulationError, match=r"step 44, t = 0\.1760 s: \d+ triangles invert within one move .* "
                                              r"after splitting the move 0 times and cutting 0 boundary folds"):
        CollapseSimulation(hard).run()


@pytest.mark.verification
def test_a_boundary_fold_below_the_mesh_size_is_cut_and_the_run_goes_on():
    # mu(I) on an adhering bed, 6.6 mm: the flow rolls over its stuck front tip; at t = 0.212 s a tongue
    # about 3 mm long folds back onto itself and its root triangle inverts even in a move of dt/8
    hard = Scenario(law="mu_i", bed="adherence", h_min=0.0066, h_max=0.02, dt=0.001, t_max=0.22,
                    bed_length=2.0, snapshot_times=[])
    sim = CollapseSimulation(hard)
    result = sim.run()
    assert result.metrics["fold_cuts"] == 1 and result.metrics["split_moves"] >= 3
    # the tongue cut off: 3.2 mm^2 of the 0.028 m^2 column (0.011 %)
    assert -1e-5 < result.metrics["fold_cut_area"] < 0
    assert abs(result.metrics["max_mass_deviation"]) < 2e-3
    assert result.time_series["time"][-1] == pytest.approx(0.22, abs=1e-12)
    assert len(geometry.crossing_segments(sim.mesh.geometry.x[sim.domain.boundary_loop, :2])) == 0


@pytest.mark.verification
def test_a_free_surface_sliding_over_itself_is_cut_although_no_triangle_inverts(monkeypatch):
    # the same case on the 1.32 cm mesh: at t = 0.370 s a folded film 2-3 mm thick near the stuck front
    # slides over itself; every triangle keeps its orientation, only the boundary crosses itself
    hard = Scenario(law="mu_i", bed="adherence", h_min=0.0132, h_max=0.04, dt=0.001, t_max=0.375,
                    bed_length=2.0, snapshot_times=[])
    calls = []
    real = MaterialDomain.fold_cut

    def record(self, move, t):
        calls.append((t, float(move.quality.min()), len(move.crossings)))
        return real(self, move, t)
    monkeypatch.setattr(MaterialDomain, "fold_cut", record)
    sim = CollapseSimulation(hard)
    result = sim.run()
    assert any(quality > 0 and crossed > 0 for _, quality, crossed in calls), calls
    assert result.metrics["fold_cuts"] == len(calls) >= 2
    assert abs(result.metrics["fold_cut_area"]) < 1e-6          # m^2, of 0.028 m^2
    assert result.time_series["time"][-1] == pytest.approx(0.375, abs=1e-12)
    loop = sim.domain.boundary_loop
    assert len(geometry.crossing_segments(sim.mesh.geometry.x[loop, :2])) == 0


@pytest.mark.unit
@pytest.mark.parametrize("wall_x", [0.0, 1e-22, 3e-10])
def test_the_surface_height_at_the_wall_sees_wall_nodes_moved_by_round_off(wall_x):
    from dolfinx.mesh import create_rectangle
    from mpi4py import MPI

    from solver.collapse.diagnostics import surface_profile
    mesh = create_rectangle(MPI.COMM_SELF, [np.array([0.0, 0.0]), np.array([0.2, 0.14])], [10, 7])
    x = mesh.geometry.x
    x[x[:, 0] < 1e-12, 0] = wall_x      # the sticky-bed runs end with their wall nodes at x ~ 1e-22 m
    h = surface_profile(mesh, np.array([0.0, 0.1, 0.2]))
    assert h == pytest.approx([0.14, 0.14, 0.14], abs=1e-12)


@pytest.mark.unit
@pytest.mark.parametrize("polygon, pairs", [
    ([[0, 0], [1, 0], [1, 1], [0, 1]], []),                                    # square
    ([[0, 0], [1, 1], [1, 0], [0, 1]], [[0, 2]]),                              # bow tie
    ([[0, 0], [2, 0], [2, 1], [1, 0], [0, 1]], [[0, 2], [0, 3]]),              # a vertex on a segment
    ([[0, 0], [3, 0], [3, 1], [2, 1], [2, 1e-9], [1, 1e-9], [1, 1], [0, 1]], []),  # a notch 1 nm off the bed
    ([[0, 0], [3, 0], [3, 1], [2, 1], [2, 0], [1, 0], [1, 1], [0, 1]], [[0, 3], [0, 4], [0, 5]]),  # onto the bed
], ids=["square", "bow tie", "touching vertex", "near miss", "collinear overlap"])
def test_crossing_segments_of_a_closed_polygon(polygon, pairs):
    found = geometry.crossing_segments(np.array(polygon, dtype=float))
    assert sorted(map(list, found)) == pairs


@pytest.mark.unit
def test_a_self_intersecting_boundary_is_refused_before_gmsh():
    size = generation.SizeField(np.array([-1.0, 2.0]), np.array([-1.0, 2.0]), np.full((2, 2), 0.2))
    kinds = np.full(4, FREE_SURFACE)
    with pytest.raises(ValueError, match=r"polygon must be simple: its segments 0 .* and 2 .* meet"):
        generation.polygon_source(np.array([[0, 0], [1, 1], [1, 0], [0, 1]], dtype=float), kinds, size)


@pytest.mark.unit
def test_a_call_that_does_not_return_ends_the_process_with_a_message():
    code = ("import time; from solver.mesh import generation\n"
            "with generation.watchdog(0.3, 'remesh of test'):\n    time.sleep(30)\nprint('returned')")
    job = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert job.returncode == generation.WATCHDOG_EXIT_STATUS == 3
    assert "remesh of test (no return within 0.3 s)" in job.stderr and "returned" not in job.stdout


@pytest.mark.verification
def test_a_failed_run_keeps_its_diagnostics_next_to_the_output(tmp_path):
    out = tmp_path / "short_bed.nc"
    scenario = json.dumps({**COARSE, "t_max": 1.0, "bed_length": 0.23, "gate": False, "snapshot_times": [],
                           "name": "short_bed"})
    job = simulate("--scenario-json", scenario, "--out", str(out))
    _, err = job.communicate(timeout=600)
    assert job.returncode == 1
    assert "scenario 'short_bed', step" in err and "reached the end of the bed (bed_length = 0.23 m)" in err
    assert not out.exists()
    failed = open_result(str(out) + ".failed.nc")
    assert failed.attrs["stop_reason"].startswith("failed: scenario 'short_bed'")
    assert int(failed["steps"]) == len(failed["time"]) > 0


# ------------------------------------------------------------------ hard-case checks
@pytest.mark.unit
def test_energy_and_finiteness_checks_of_a_run(coarse_run, tmp_path):
    from study import hard_cases

    path = str(tmp_path / "run.nc")
    write_result(coarse_run, path)
    ds = open_result(path)
    released = ds["potential_energy_released"].values
    assert released[-1] > 0 and np.all(ds["kinetic_energy"].values <= released + 1e-12)
    assert hard_cases.energy_excess(ds) == 0.0
    assert hard_cases.non_finite(ds) == []
    row = hard_cases.run_row("coarse", 0, ds)
    assert row["passed"] and row["completed"] and row["finite"] and row["mass"] and row["energy"]
    # a NaN anywhere, or an inf outside the inertial number, fails the check
    ds["mesh0_viscosity"].values[0] = np.inf
    ds["mesh0_inertial_number"].values[0] = np.inf
    assert hard_cases.non_finite(ds) == ["mesh0_viscosity"]
    ds["kinetic_energy"].values[10] = released.max() * 1.5
    assert hard_cases.energy_excess(ds) == pytest.approx(1.5 - released[10] / released.max(), rel=1e-9)


@pytest.mark.unit
@pytest.mark.parametrize("p, D", [(0.0, 0.0), (0.0, 5.0), (-3.0, 0.0), (-3.0, 2.0), (1e-300, 0.0), (1e-300, 1e300)])
def test_the_mu_i_law_at_zero_pressure_and_rest_is_finite(p, D):
    from solver.physics import constitutive as law
    from solver.physics.rheology import Rheology

    rheology = Rheology(law="mu_i")
    eta = rheology.viscosity(np.array([D]), np.array([p]))
    assert np.isfinite(eta).all() and eta[0] >= rheology.eta_min
    kappa = rheology.yield_limit(np.array([p]))
    assert np.isfinite(kappa).all() and kappa[0] >= 0
    I = law.inertial_number(np.array([D]), np.array([p]), rheology.k)
    assert not np.isnan(I).any()
    mu = law.friction_coefficient_mu_i(I, rheology.mu_s, rheology.mu_2, rheology.I0)
    assert rheology.mu_s <= mu[0] <= rheology.mu_2


# ------------------------------------------------------------------ bad input
BAD_SCENARIOS = [
    ({"rho": 0.0}, "rho", "must be a number > 0"),
    ({"rho": -1550.0}, "rho", "must be a number > 0"),
    ({"k": 0.0}, "k", "must be a number > 0"),               # grain size: k = d sqrt(rho_s)
    ({"k": -0.035}, "k", "must be a number > 0"),
    ({"law": "constant", "eta": 0.0}, "eta", "must be a number > 0"),
    ({"law": "constant", "eta": -1.0}, "eta", "must be a number > 0"),
    ({"eta_min": 0.0}, "eta_min", "must be a number > 0"),
    ({"dt": 0.0}, "dt", "must be a number > 0"),
    ({"dt": -1e-3}, "dt", "must be a number > 0"),
    ({"mu_2": 0.4}, "mu_2", "must be >= mu_s = 0.48 (eq. 11)"),
    ({"theta": 90.0}, "theta", "slope angle must be in (-90, 90) degrees"),
    ({"theta": 120.0}, "theta", "slope angle must be in (-90, 90) degrees"),
    ({"h0": -0.14}, "h0", "must be a number > 0"),
    ({"r0": -0.2}, "r0", "must be a number > 0"),
    ({"t_max": 0.5, "snapshot_times": [0.2, 0.9]}, "snapshot_times", "every time must be in (0, t_max = 0.5 s]"),
    ({"viscosity": 1.0}, "viscosity", "unknown scenario key"),
    ({"rho": "1550"}, "rho", "must be a number"),
    ({"dt": True}, "dt", "must be a number"),
    ({"gate": "yes"}, "gate", "must be true or false"),
    ({"min_iterations": 20.5}, "min_iterations", "must be an integer"),
    ({"max_iterations": True}, "max_iterations", "must be an integer"),
    ({"law": None}, "law", "must be a string"),
    ({"snapshot_times": 0.5}, "snapshot_times", "must be a list of numbers"),
    ({"snapshot_times": ["early"]}, "snapshot_times", "must be a list of numbers"),
    ({"size_pressure": "high"}, "size_pressure", "must be a number or null"),
]


@pytest.mark.unit
@pytest.mark.parametrize("entries, key, rule", BAD_SCENARIOS, ids=[f"{c[1]}={list(c[0].values())[-1]!r}"
                                                                   for c in BAD_SCENARIOS])
def test_the_api_rejects_a_bad_value_naming_key_and_rule(entries, key, rule):
    with pytest.raises(ParameterError) as err:
        Scenario.from_dict(entries)
    assert err.value.key == key and rule in str(err.value)


@pytest.mark.unit
@pytest.mark.parametrize("key, value, rule", [("pressure_relaxation", 0.0, "must be in (0, 1]"),
                                              ("normal_stress_relaxation", 0.0, "must be in (0, 1]"),
                                              ("normal_stress_relaxation", 1.5, "must be in (0, 1]"),
                                              ("normal_stress_relaxation", "0.3", "must be a number"),
                                              ("max_iterations", True, "must be an integer")])
def test_the_algorithm_settings_reject_a_relaxation_outside_zero_one(key, value, rule):
    with pytest.raises(ParameterError) as err:
        AlgorithmSettings(**{key: value})
    assert err.value.key == key and rule in str(err.value)


BAD_SECTIONS = [
    ("hard_cases", {"refined": {"h_min": 0.01}}, "hard_cases: cases = None: is required"),
    ("hard_cases", {"cases": {"a": {}}}, "hard_cases: refined = None: is required"),
    ("hard_cases", {"cases": {"a": {"dt": -1.0}}, "refined": {"h_min": 0.01}}, "dt = -1.0: must be a number > 0"),
    ("hard_cases", {"cases": {"a": {"bogus": 1}}, "refined": {"h_min": 0.01}}, "bogus = 1: unknown scenario key"),
    ("speed_vs_error", {"cases": {}, "sweeps": {}}, "speed_vs_error: reference = None: is required"),
]


@pytest.mark.unit
@pytest.mark.parametrize("name, section, words", BAD_SECTIONS, ids=[c[2][:30] for c in BAD_SECTIONS])
def test_config_sections_reject_missing_keys_and_bad_values(name, section, words):
    from study.hard_cases import hard_case_runs
    from study.speed_vs_error import sweep_runs

    reader = hard_case_runs if name == "hard_cases" else sweep_runs
    with pytest.raises(ParameterError) as err:
        reader(section, source=f"config: {name}")
    assert words in str(err.value)


def run_script(script, *args):
    return subprocess.run([sys.executable, os.path.join(ROOT, "workflow", "scripts", script), *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)


BAD_CLI = [
    (["--scenario-json", "{not json"], "--scenario-json = '{not json': not valid JSON"),
    (["--scenario-json", "[1, 2]"], "--scenario-json = [1, 2]: must be a JSON mapping of scenario keys"),
    (["--scenario-json", '{"dt": 0}'], "dt = 0: must be a number > 0"),
    (["--scenario-json", '{"mu_2": 0.1}'], "mu_2 = 0.1: must be >= mu_s"),
    (["--scenario-json", "{}", "--mesh", "missing.msh"], "mesh file missing.msh does not exist"),
    (["--scenario-json", "{}", "--checkpoint-every", "-1"], "--checkpoint-every = -1.0: must be a number of seconds"),
]


@pytest.mark.verification
@pytest.mark.parametrize("args, words", BAD_CLI, ids=[w[:25] for _, w in BAD_CLI])
def test_the_simulation_script_rejects_bad_arguments_and_overwrites_nothing(tmp_path, args, words):
    out = tmp_path / "collapse.nc"
    out.write_text("an earlier result")
    done = run_script("simulate_collapse.py", *args, "--out", str(out))
    assert done.returncode == 2 and words in done.stderr, done.stderr[-2000:]
    assert out.read_text() == "an earlier result"


@pytest.fixture(scope="module")
def damaged_results(coarse_run, tmp_path_factory):
    folder = tmp_path_factory.mktemp("damaged")
    good = str(folder / "good.nc")
    write_result(coarse_run, good)
    data = open(good, "rb").read()
    (folder / "truncated.nc").write_bytes(data[: len(data) // 3])
    (folder / "text.nc").write_text("not a NetCDF file\n")
    return folder


PLOTTING = [
    ("paper_figure.py", lambda nc, out: ["--figure", "fig06_mu_i_vs_eta1_theta0", "--run", f"reference={nc}",
                                          "--run", f"other={nc}", "--out", out]),
    ("deposits_figure.py", lambda nc, out: [nc, "--out", out]),
    ("metrics_table.py", lambda nc, out: ["--csv", out, "--nc", out + ".nc", nc]),
    ("report.py", lambda nc, out: ["--figures", os.path.dirname(out), "--out", out, nc]),
    ("hard_cases.py", lambda nc, out: ["--section-json", json.dumps(
        {"cases": {"a": {}}, "refined": {"h_min": 0.01}}), "--csv", out, "--nc", out + ".nc", "--figure",
        out + ".png", "--section", out + ".md", nc]),
]


@pytest.mark.verification
@pytest.mark.parametrize("damage", ["truncated.nc", "text.nc", "missing.nc"])
@pytest.mark.parametrize("script, arguments", PLOTTING, ids=[p[0] for p in PLOTTING])
def test_post_processing_scripts_reject_a_damaged_result_file(damaged_results, tmp_path, script, arguments, damage):
    nc = str(damaged_results / damage)
    out = str(tmp_path / "output")
    done = run_script(script, *arguments(nc, out))
    assert done.returncode == 2, done.stderr[-2000:]
    assert nc in done.stderr and ("not a readable NetCDF file" in done.stderr or "does not exist" in done.stderr)
    assert os.listdir(tmp_path) == []

"""Determinism, and checkpoints: a run continued from one (in the process, or by the simulation script after
SIGKILL) ends as the uninterrupted run; one of other settings, or a damaged one, is refused."""
import json
import os
import signal
import time

import numpy as np
import pytest

from coarse_collapse import COARSE, assert_same_run, simulate
from solver.collapse import simulation as collapse
from solver.io.archive import open_result
from solver.collapse.simulation import CheckpointError, CollapseSimulation
from solver.collapse.scenario import Scenario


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

"""The command-line entry point ``python -m solver``."""
import json
import subprocess
import sys

import pandas as pd
import pytest

pytestmark = pytest.mark.verification

CONFIG = """
defaults: {law: constant, eta: 1.0, h_min: 0.01, h_max: 0.02, dt: 2.0e-3, dt_control: fixed, t_max: 0.02, snapshot_times: []}
scenarios:
  with_gate: {}
  no_gate: {gate: false}
"""


def run(*args):
    return subprocess.run([sys.executable, "-m", "solver", *args], capture_output=True, text=True)


@pytest.fixture()
def config(tmp_path):
    path = tmp_path / "config.yaml"
    path.write_text(CONFIG)
    return path


def test_list_and_run_with_outputs(config, tmp_path):
    assert run("list", str(config)).stdout.split() == ["with_gate", "no_gate"]
    out = tmp_path / "out"
    checkpoint = tmp_path / "no_gate.ckpt"
    done = run("run", str(config), "--scenario", "no_gate", "--out", str(out), "--progress-every", "0",
               "--checkpoint", str(checkpoint), "--checkpoint-every", "0")
    assert done.returncode == 0, done.stderr[-2000:]
    assert "t = 0.002 s" in done.stderr and "ETA" in done.stderr
    assert not checkpoint.exists()      # written at every step, removed at the end
    series = pd.read_csv(out / "timeseries.csv")
    assert len(series) == 10 and series["time"].iloc[-1] == pytest.approx(0.02)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["steps"] == 10 and metrics["scenario"]["gate"] is False
    assert abs(metrics["mass_drift"]) < 1e-3
    import xarray as xr
    with xr.open_dataset(out / "collapse.nc") as ds:
        assert ds.attrs["scenario_name"] == "no_gate" and int(ds["steps"]) == 10
    budget = run("budget", str(out / "collapse.nc"))
    assert budget.returncode == 0, budget.stderr[-2000:]
    lines = budget.stdout.splitlines()
    assert lines[0].startswith("no_gate: ") and lines[1].split()[:4] == ["t", "(s)", "work", "E_k"]
    last = lines[-1].split()       # the end: the final state is stored, so its areas are given
    assert float(last[0]) == pytest.approx(0.02) and len(last) == 1 + 9 + 3
    work, kinetic, dissipated, mesh, unbalanced = (float(last[1]), float(last[2]), sum(map(float, last[3:8])),
                                                   float(last[8]), float(last[9]))
    assert unbalanced == pytest.approx(work - kinetic - dissipated + mesh, abs=2e-5)
    assert abs(unbalanced) < 0.01 * work


def test_budget_refuses_an_archive_without_the_budget_naming_it(tmp_path):
    from solver import runtime
    runtime.configure()
    from solver.collapse.scenario import Scenario
    from solver.collapse.simulation import run_collapse
    from solver.io.archive import result_dataset, write_atomic
    result = run_collapse(Scenario(name="old", law="constant", h_min=0.02, h_max=0.04, dt=2e-3, dt_control="fixed",
                                   t_max=0.004, snapshot_times=[]))
    ds = result_dataset(result).drop_vars(["gravity_power", "viscous_dissipation"])
    path = str(tmp_path / "old.nc")
    write_atomic(ds, path)
    refused = run("budget", path)
    assert refused.returncode == 2 and refused.stdout == ""
    assert refused.stderr.startswith(f"error: {path}") and "archived without the energy budget" in refused.stderr
    missing = run("budget", str(tmp_path / "none.nc"))
    assert missing.returncode == 2 and "result file does not exist" in missing.stderr


@pytest.mark.parametrize("extra, message", [
    (["--scenario", "no_gate", "--set", "dt=-1"], "['no_gate']['dt'] = -1: -1 is less than or equal to the minimum of 0"),
    (["--scenario", "nope"], "--scenario = 'nope': not in "),
    ([], "has several scenarios: with_gate, no_gate"),
    (["--scenario", "no_gate", "--set", "bogus=1"], "['no_gate']['bogus'] = 1: unknown key"),
    (["--scenario", "no_gate", "--set", "gate=maybe"], "['no_gate']['gate'] = 'maybe': 'maybe' is not of type 'boolean'"),
    (["--scenario", "no_gate", "--set", "rho"], "--set = 'rho': must be key=value"),
    (["--scenario", "no_gate", "--checkpoint-every", "-5"], "--checkpoint-every = -5.0: must be a number of seconds"),
])
def test_bad_input_is_rejected_before_simulating(config, extra, message):
    done = run("run", str(config), *extra)
    assert done.returncode == 2 and message in done.stderr


# (config file, words of the message): refused by the same check as the pipeline's, before anything runs
BAD_FILES = [
    ("", "the file is empty or has only comments"),
    ("# nothing but a comment\n", "the file is empty or has only comments"),
    ("scenarios: {'a/b': {}}\n", "['scenarios'] = 'a/b': 'a/b' does not match"),
    ("scenarios: {'with space': {}}\n", "['scenarios'] = 'with space': 'with space' does not match"),
    ("name: a/b\nt_max: 0.1\n", "name = 'a/b': 'a/b' does not match"),
    ("t_max: 1.0e+9\n", "['t_max'] = 1000000000.0: 1000000000.0 is greater than the maximum of 1000"),
    ("t_max: 1.0e9\n", "['t_max'] = 1000000000.0: 1000000000.0 is greater than the maximum of 1000"),
    ("law: mu_i\neta: .nan\n", "['eta'] = nan: must be a finite number (NaN and infinity are refused)"),
    ("law: constant\nk: .nan\n", "['k'] = nan: must be a finite number"),
    ("scenarios: {a: {etta: 1}}\n", "['scenarios']['a']['etta'] = 1: unknown key (did you mean 'eta'?)"),
    ("scenarios: {a: {dt: 1e-3}\n  b: 3}\n", ", line 2, column 3 = 'b: 3}': not valid YAML"),
]


@pytest.mark.parametrize("text, words", BAD_FILES, ids=[f"bad{i}" for i in range(len(BAD_FILES))])
@pytest.mark.parametrize("command", ["run", "list"])
def test_a_file_the_pipeline_would_refuse_is_refused_naming_it(tmp_path, command, text, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    done = run(command, str(path), *(["--out", str(out)] if command == "run" else []))
    assert done.returncode == 2, done.stderr[-2000:]
    assert done.stderr.startswith(f"error: {path}") and words in done.stderr
    assert len(done.stderr.splitlines()) == 1
    assert not out.exists()


def test_set_accepts_exponent_numbers_and_checks_them_as_the_file(config):
    done = run("run", str(config), "--scenario", "no_gate", "--set", "t_max=1e9")
    assert done.returncode == 2 and "with --set: ['scenarios']['no_gate']['t_max'] = 1000000000.0" in done.stderr
    done = run("run", str(config), "--scenario", "no_gate", "--set", "dt=4e-3", "--set", "t_max=2e-2",
               "--progress-every", "0")
    assert done.returncode == 0, done.stderr[-2000:]
    assert "t = 0.004 s" in done.stderr and "5 steps" in done.stdout


def test_identical_scenarios_are_reported_by_name(tmp_path):
    path = tmp_path / "same.yaml"
    path.write_text("defaults: {dt: 1e-3}\nscenarios: {a: {}, b: {dt: 0.001}, c: {dt: 2e-3}}\n")
    done = run("list", str(path))
    assert done.returncode == 0 and done.stdout.split() == ["a", "b", "c"]
    assert done.stderr == f"warning: {path}: scenarios 'a', 'b' are identical but for their names (each would be simulated)\n"


def test_the_readme_command_line_example_parses_and_starts(tmp_path):
    """The README's command, with a t_max of 3 steps (and no snapshots) so that it ends at once."""
    import os
    import re
    import shlex
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    line = re.search(r"^\S*python -m solver run .*$", open(os.path.join(root, "README.md")).read(), re.M).group(0)
    args = shlex.split(line)[3:]
    assert args[:4] == ["run", "config/quick.yaml", "--scenario", "mu_i_theta0"] and "dt=5e-4" in args
    args[args.index("--out") + 1] = str(tmp_path / "run")
    done = subprocess.run([sys.executable, "-m", "solver", *args, "--set", "t_max=1.5e-3", "--set", "snapshot_times=[]"],
                          capture_output=True, text=True, cwd=root)
    assert done.returncode == 0, done.stderr[-2000:]
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["steps"] == 3 and metrics["scenario"]["dt"] == 5e-4


@pytest.mark.parametrize("value, expected", [
    ({"front_stop_time": float("nan")}, '{"front_stop_time": null}'),
    ({"a": [float("inf"), 1.0], "b": {"c": -float("inf")}}, '{"a": [null, 1.0], "b": {"c": null}}'),
    ({"runout": 0.25, "steps": 3, "stop_reason": "t_max"}, '{"runout": 0.25, "steps": 3, "stop_reason": "t_max"}'),
])
def test_metrics_json_is_standard_json_without_nan(value, expected):
    from solver.cli import standard_json
    assert json.dumps(standard_json(value), allow_nan=False) == expected

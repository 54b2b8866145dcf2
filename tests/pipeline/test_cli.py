"""The command-line entry point ``python -m solver``."""
import json
import subprocess
import sys

import pandas as pd
import pytest

pytestmark = pytest.mark.verification

CONFIG = """
defaults: {law: constant, eta: 1.0, h_min: 0.01, h_max: 0.02, dt: 2.0e-3, t_max: 0.02, snapshot_times: []}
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


@pytest.mark.parametrize("extra, message", [
    (["--scenario", "no_gate", "--set", "dt=-1"], "dt = -1: must be a number > 0"),
    (["--scenario", "nope"], "--scenario = 'nope': not in "),
    ([], "has several scenarios: with_gate, no_gate"),
    (["--scenario", "no_gate", "--set", "bogus=1"], "bogus = 1: unknown scenario key"),
    (["--scenario", "no_gate", "--set", "gate=maybe"], "gate = 'maybe': must be true or false"),
    (["--scenario", "no_gate", "--set", "rho"], "--set = 'rho': must be key=value"),
    (["--scenario", "no_gate", "--checkpoint-every", "-5"], "--checkpoint-every = -5.0: must be a number of seconds"),
])
def test_bad_input_is_rejected_before_simulating(config, extra, message):
    done = run("run", str(config), *extra)
    assert done.returncode == 2 and message in done.stderr

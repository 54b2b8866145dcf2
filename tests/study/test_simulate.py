"""study.simulate through the simulation script: a failed run keeps its diagnostics next to the output."""
import json

import pytest

from coarse_collapse import COARSE, simulate
from solver.io.archive import open_result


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

"""The hard-case checks of a run (energy, finiteness) and the hard_cases / speed_vs_error config sections."""
import numpy as np
import pytest

from solver.errors import ParameterError
from solver.io.archive import open_result, write_result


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
    from study.sweeps import sweep_runs

    reader = hard_case_runs if name == "hard_cases" else sweep_runs
    with pytest.raises(ParameterError) as err:
        reader(section, source=f"config: {name}")
    assert words in str(err.value)

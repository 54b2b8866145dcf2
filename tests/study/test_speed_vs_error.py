"""The speed-against-error sweep (study.speed_vs_error): its runs, Richardson extrapolation, the Pareto front."""
import math

import numpy as np
import pytest

from solver.errors import ParameterError
from study import speed_vs_error


@pytest.mark.unit
def test_richardson_recovers_order_and_limit():
    h = np.array([4.0, 2.0, 1.0]) * 1e-3
    order, limit, error = speed_vs_error.richardson(list(0.25 + 3e3 * h ** 2), 2.0)
    assert order == pytest.approx(2.0, abs=1e-9)
    assert limit == pytest.approx(0.25, abs=1e-12)
    assert error == pytest.approx(3e3 * 1e-6, rel=1e-9)
    order, limit, error = speed_vs_error.richardson([1.0, 1.1, 1.05], 2.0)   # not monotone
    assert math.isnan(order) and limit == 1.05 and error == pytest.approx(0.05)


SECTION = dict(cases={"eta1": {"law": "constant", "eta": 1.0}},
               base={"h_min": 0.02, "h_max": 0.04, "t_max": 0.1, "min_iterations": 60},
               reference="mesh", sweeps={"mesh": [{"h_min": 0.03, "h_max": 0.06}, {"h_min": 0.02, "h_max": 0.04}],
                                         "iterations": [{"min_iterations": 10}, {"min_iterations": 60}]})


@pytest.mark.unit
def test_sweep_runs_share_identical_settings():
    runs, membership = speed_vs_error.sweep_runs(SECTION)
    # the base level of the mesh sweep and min_iterations 60 are one run
    assert len(runs) == 3, sorted(runs)
    shared = "eta1_h20mm-40mm_dt1ms_it60"
    assert sorted(membership[shared]) == [("eta1", "iterations", 1), ("eta1", "mesh", 1)]
    assert runs[shared].name == shared and runs[shared].snapshot_times == ()
    assert speed_vs_error.reference_runs(SECTION, membership) == {"eta1": ["eta1_h30mm-60mm_dt1ms_it60", shared]}


@pytest.mark.unit
@pytest.mark.parametrize("change, key", [(dict(reference="time_step"), "reference"),
                                         (dict(sweeps={"mesh": []}), "sweeps: mesh"),
                                         (dict(base={"dt": -1.0}), "dt")])
def test_sweep_rejects_bad_sections(change, key):
    with pytest.raises(ParameterError, match=key):
        speed_vs_error.sweep_runs({**SECTION, **change})


@pytest.mark.unit
def test_pareto_front_and_cheapest_run_within_one_percent():
    rows = [dict(run="a", wall_time=10.0, runout_error=0.05), dict(run="b", wall_time=20.0, runout_error=0.008),
            dict(run="c", wall_time=30.0, runout_error=0.02), dict(run="d", wall_time=40.0, runout_error=0.001)]
    assert [r["run"] for r in speed_vs_error.pareto_front(rows)] == ["a", "b", "d"]
    assert speed_vs_error.cheapest_within(rows)["run"] == "b"
    assert speed_vs_error.cheapest_within(rows, tolerance=1e-4) is None


@pytest.mark.unit
def test_sweep_refuses_a_swept_setting_missing_from_the_run_name():
    """rest_speed is not part of a run's name: sweeping it would silently merge two different runs."""
    section = {**SECTION, "sweeps": {"mesh": SECTION["sweeps"]["mesh"], "rest": [{"rest_speed": 0.001}, {}]}}
    with pytest.raises(ParameterError, match="NAMED_SETTINGS"):
        speed_vs_error.sweep_runs(section)

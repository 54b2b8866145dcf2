"""The speed-against-error sweep (study.speed_vs_error): its runs, Richardson extrapolation, the Pareto front."""
import math

import numpy as np
import pytest

from solver.errors import ParameterError
from study import speed_vs_error, sweeps


@pytest.mark.unit
def test_richardson_recovers_order_and_limit():
    h = np.array([4.0, 2.0, 1.0]) * 1e-3
    order, limit, error = sweeps.richardson(list(0.25 + 3e3 * h ** 2), 2.0)
    assert order == pytest.approx(2.0, abs=1e-9)
    assert limit == pytest.approx(0.25, abs=1e-12)
    assert error == pytest.approx(3e3 * 1e-6, rel=1e-9)
    order, limit, error = sweeps.richardson([1.0, 1.1, 1.05], 2.0)   # not monotone
    assert math.isnan(order) and limit == 1.05 and error == pytest.approx(0.05)


SECTION = dict(cases={"eta1": {"law": "constant", "eta": 1.0}},
               base={"h_min": 0.02, "h_max": 0.04, "t_max": 0.1, "min_iterations": 60},
               reference="mesh", sweeps={"mesh": [{"h_min": 0.03, "h_max": 0.06}, {"h_min": 0.02, "h_max": 0.04}],
                                         "iterations": [{"min_iterations": 10}, {"min_iterations": 60}]})


@pytest.mark.unit
def test_sweep_runs_share_identical_settings():
    runs, membership = sweeps.sweep_runs(SECTION)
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
        sweeps.sweep_runs({**SECTION, **change})


@pytest.mark.unit
def test_pareto_front_and_cheapest_run_within_one_percent():
    rows = [dict(run="a", wall_time=10.0, error=0.05), dict(run="b", wall_time=20.0, error=0.008),
            dict(run="c", wall_time=30.0, error=0.02), dict(run="d", wall_time=40.0, error=0.001)]
    assert [r["run"] for r in speed_vs_error.pareto_front(rows)] == ["a", "b", "d"]
    assert speed_vs_error.cheapest_within(rows)["run"] == "b"
    assert speed_vs_error.cheapest_within(rows, tolerance=1e-4) is None


@pytest.mark.unit
def test_sweep_refuses_a_swept_setting_missing_from_the_run_name():
    """rest_speed is not part of a run's name: sweeping it would silently merge two different runs."""
    section = {**SECTION, "sweeps": {"mesh": SECTION["sweeps"]["mesh"], "rest": [{"rest_speed": 0.001}, {}]}}
    with pytest.raises(ParameterError, match="NAMED_SETTINGS"):
        sweeps.sweep_runs(section)


def _levels(*settings):
    from solver.collapse.scenario import Scenario
    return [Scenario(**entries) for entries in settings]


@pytest.mark.unit
def test_refined_setting_is_the_one_setting_divided_by_a_fixed_ratio():
    mesh = _levels(*({"h_min": h, "h_max": 3 * h} for h in (0.0132, 0.0066, 0.0033)))
    assert speed_vs_error.refined_setting(mesh) == ("h_min", pytest.approx(2.0, rel=1e-12))
    tolerance = _levels({"residual_tol": 0.1}, {"residual_tol": 0.01}, {"residual_tol": 0.001})
    assert speed_vs_error.refined_setting(tolerance) == ("residual_tol", pytest.approx(10.0, rel=1e-12))
    assert speed_vs_error.refined_setting(tolerance[:2]) is None                       # two levels: no order
    assert speed_vs_error.refined_setting(_levels({"dt": 4e-3}, {"dt": 2e-3}, {"dt": 0.5e-3})) is None   # ratios 2, 4
    assert speed_vs_error.refined_setting(_levels({"dt": 1e-3}, {"dt": 2e-3}, {"dt": 4e-3})) is None    # coarsened
    both = _levels({"dt": 4e-3, "residual_tol": 0.1}, {"dt": 2e-3, "residual_tol": 0.05}, {"dt": 1e-3, "residual_tol": 0.025})
    assert speed_vs_error.refined_setting(both) is None                                # two settings at once


@pytest.mark.unit
def test_observed_orders_of_every_sweep_that_refines_one_setting():
    """A second-order r_f in dt and a first-order one in residual_tol are recovered; a sweep of variants has no order."""
    import json
    import xarray as xr

    section = dict(cases={"eta1": {"law": "constant", "eta": 1.0}}, base={"h_min": 0.02, "h_max": 0.04}, reference="dt",
                   sweeps={"dt": [{"dt": d, "dt_control": "fixed"} for d in (4e-3, 2e-3, 1e-3)],
                           "tol": [{"residual_tol": t} for t in (0.1, 0.01, 0.001)],
                           "variants": [{"accelerator": a} for a in ("none", "nesterov")]})
    runs, membership = sweeps.sweep_runs(section)
    datasets = {}
    for name, scenario in runs.items():
        runout = 0.2 + 1e3 * scenario.dt ** 2 + 0.05 * scenario.residual_tol * (scenario.dt_control == "courant")
        datasets[name] = xr.Dataset({"runout": runout, "final_height": 0.14, "front_stop_time": 0.5},
                                    attrs={"scenario": json.dumps(scenario.as_dict()), "stop_reason": "at rest"})
    orders = speed_vs_error.observed_orders(datasets, membership)
    assert sorted(orders) == [("eta1", "dt"), ("eta1", "tol")]
    order, extrapolated, error = orders[("eta1", "dt")]["estimates"]["runout"]
    assert orders[("eta1", "dt")]["setting"] == "dt" and order == pytest.approx(2.0, abs=1e-9)
    assert extrapolated == pytest.approx(0.2, abs=1e-12) and error == pytest.approx(1e-3 / 0.201, rel=1e-9)
    assert orders[("eta1", "tol")]["estimates"]["runout"][0] == pytest.approx(1.0, abs=1e-9)
    assert math.isnan(orders[("eta1", "dt")]["estimates"]["final_height"][0])          # no change: no order
    reference = speed_vs_error.reference_estimates(orders, section)
    assert list(reference) == ["eta1"] and reference["eta1"]["runout"] == (order, extrapolated, error)
    datasets[next(n for n in runs if "dt2ms" in n and "fixed" in n)].attrs["stop_reason"] = "failed: x"
    assert speed_vs_error.observed_orders(datasets, membership)[("eta1", "dt")]["estimates"] == {}


@pytest.mark.unit
def test_no_errors_against_a_failed_reference():
    """A reference that failed part-way gives every run of its case NaN errors, and the section says why."""
    import json
    import xarray as xr

    runs, membership = sweeps.sweep_runs(SECTION)
    x = np.linspace(0.0, 0.3, 31)
    datasets = {}
    for name, scenario in runs.items():
        fine = name == "eta1_h20mm-40mm_dt1ms_it60"             # the reference (finest mesh level)
        datasets[name] = xr.Dataset(
            {"runout": 0.03 if fine else 0.21, "final_height": 0.14, "front_stop_time": 0.1 if fine else 0.45,
             "end_time": 0.1 if fine else 0.6, "wall_time": 10.0, "steps": 100, "total_iterations": 1500,
             "surface_height": (("time", "x"), np.vstack([0.14 * (x < 0.21)] * 2))}, coords={"x": x},
            attrs={"scenario": json.dumps(scenario.as_dict()),
                   "stop_reason": "failed: did not converge" if fine else "at rest"})
    rows = speed_vs_error.error_table(datasets, SECTION, membership)
    assert len(rows) == 4 and sum(row["failed"] for row in rows) == 2      # the reference is in two sweeps
    assert all(math.isnan(row[column]) for row in rows for column in ("runout_error", "profile_error"))
    text = speed_vs_error.report_section(rows, {}, orders={})
    assert "**The reference `eta1_h20mm-40mm_dt1ms_it60` failed** at t = 0.1000 s (failed: did not converge)" in text
    assert "Least costly run" not in text


@pytest.mark.unit
def test_a_case_named_like_a_ladder_must_be_that_ladders_case():
    ladders = {"cases": {"eta1": {"law": "constant", "eta": 1.0}, "other": {}}}
    assert speed_vs_error.ladder_cases(SECTION, ladders) == ["eta1"]
    assert speed_vs_error.ladder_cases(SECTION, None) == []
    with pytest.raises(ParameterError, match=r"cases: eta1.*differs from the mesh ladders' case 'eta1'"):
        speed_vs_error.ladder_cases(SECTION, {"cases": {"eta1": {"law": "constant", "eta": 0.1}}})


@pytest.mark.unit
def test_errors_against_a_ladders_limit_on_the_first_quantity_that_converges():
    """r_f oscillates on the ladder, r(h > 1 mm) converges: the errors are on r(h > 1 mm), against its
    Richardson limit, with the limit's own error estimate; the ladder's rows come as the CSV gives them."""
    from study import error_bars, mesh_ladders

    h = (0.0132, 0.0066, 0.0033)
    limit = {"runout": [0.212, 0.215, 0.2134], "runout_h1mm": [0.2105, 0.2135, 0.2143]}
    rows = [dict(case="eta1", sweep="ladder", level=k, run=f"l{k}", ladder=True, h_min=h_min, failed=False,
                 wall_time=10.0 * 4 ** k, deposit_difference=float("nan"), end_time=0.6, stop_reason="at rest",
                 **{q: limit.get(q, [0.2, 0.2, 0.2])[k] for q in mesh_ladders.QUANTITIES}) for k, h_min in enumerate(h)]
    references = error_bars.ladder_references(rows)["eta1"]
    assert error_bars.reference_quantity(references) == "runout_h1mm"
    target = references["runout_h1mm"]
    # differences +3.0 then +0.8 mm (order 1.91): the limit 0.2143 + 0.0008 / (2^1.91 - 1)
    assert target["value"] == pytest.approx(0.2143 + 0.0008 / (2 ** math.log2(3.0 / 0.8) - 1), rel=1e-9)
    assert target["error"] == pytest.approx(target["value"] - 0.2143, rel=1e-9) and target["wall_time"] == 160.0
    sweep_rows = [dict(case="eta1", run="a", failed=False, runout_error=0.01, reference=True)]
    datasets = {"a": None}
    speed_vs_error.against_ladders(sweep_rows, datasets, {})            # no ladder: unchanged
    assert sweep_rows[0]["reference"] is True and "reference_value" not in sweep_rows[0]


@pytest.mark.unit
def test_the_ladder_inputs_are_refused_naming_the_argument():
    with pytest.raises(ParameterError, match="--ladder-section-json.*not valid JSON"):
        speed_vs_error.ladder_rows("{not json", [])
    with pytest.raises(ParameterError, match="--ladder-section-json: ladder"):
        speed_vs_error.ladder_rows('{"cases": {"a": {}}, "sweeps": {"s": [{}]}}', [])


@pytest.mark.unit
def test_a_run_is_compared_with_the_ladders_limit_only_at_the_same_end_state(monkeypatch):
    target = dict(value=0.2, error=0.001, trend="converges", method="Richardson", run="l2", wall_time=100.0,
                  end_time=0.6, at_rest=True, residual_tol=0.01)
    monkeypatch.setattr(speed_vs_error, "deposit_measures", lambda ds: {"runout": ds})
    rows = [dict(case="eta1", run=run, failed=False, end_time=end, stop_reason=reason, reference=True)
            for run, end, reason in (("rest", 0.7, "at rest (max |u| < 0.005 m/s)"), ("cut", 0.4, "t_max = 0.4 s reached"))]
    speed_vs_error.against_ladders(rows, {"rest": 0.202, "cut": 0.19}, {"eta1": {"runout": target}})
    assert rows[0]["error"] == pytest.approx(0.01) and rows[0]["reference_error"] == pytest.approx(0.005)
    assert rows[0]["reference"] is False and rows[0]["reference_tolerance"] == 0.01
    assert math.isnan(rows[1]["error"]) and rows[1]["reference_method"].startswith("not comparable")

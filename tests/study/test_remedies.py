"""The remedy columns of the hard-case table, from solver.fields.RUN_EVENTS (study.remedies)."""
import importlib

import pytest

from solver import fields


def hard_case_row(**remedies):
    row = dict(case="a", run="hard_a", h_min=0.01, dt=0.001, stop_reason="t_max = 1 s reached", runout=0.3,
               runout_change=float("nan"), final_height=0.1, final_height_change=float("nan"),
               max_mass_deviation=1e-4, energy_excess=0.0, wall_time=10.0, non_finite="", passed=True,
               completed=True, finite=True, mass=True, energy=True, fold_cut_area=1e-5, landing_area=2e-5)
    return {**row, **remedies}


@pytest.mark.unit
def test_a_remedy_added_to_the_registry_is_a_column_of_the_hard_case_table(monkeypatch):
    from study import hard_cases, remedies

    counts = dict(time_step_cuts=1, relaxed_retries=2, split_moves=0, fold_cuts=3, touchdowns=4, closed_notches=6,
                  landings=7)
    assert set(remedies.REMEDIES) >= set(counts) and "restarts" not in remedies.REMEDIES
    assert {"fold_cut_area", "landing_area", "area_given_back"}.isdisjoint(remedies.REMEDIES)
    assert remedies.AMOUNTS == {"fold_cuts": "fold_cut_area", "landings": "landing_area"}
    text = hard_cases.report_section([hard_case_row(**counts)])
    assert ("| time step cuts / relaxed retries / split moves / fold cuts (area) / touchdowns / closed notches / "
            "landings (area) |") in text
    assert " 1 / 2 / 0 / 3 (+0.001 %) / 4 / 6 / 7 (+0.002 %) " in text
    try:
        # a remedy that does not exist yet (the registry's last entry is not a remedy)
        monkeypatch.setitem(fields.RUN_EVENTS, "front_landings", fields.Field("1", "landings of the front"))
        importlib.reload(remedies)
        importlib.reload(hard_cases)
        assert remedies.REMEDIES[-1] == "front_landings"
        text = hard_cases.report_section([hard_case_row(**counts, front_landings=5)])
        assert "landings (area) / front landings |" in text
        assert " 1 / 2 / 0 / 3 (+0.001 %) / 4 / 6 / 7 (+0.002 %) / 5 |" in text
        assert "front landings: landings of the front" in text
        assert hard_cases.COLUMN_ATTRS["front_landings"]["long_name"] == "landings of the front"
        assert remedies.remedy_counts({"time_step_cuts": 1}) == dict.fromkeys(remedies.REMEDIES, 0) | {
            "time_step_cuts": 1}
    finally:
        monkeypatch.undo()
        importlib.reload(remedies)
        importlib.reload(hard_cases)
    assert "front_landings" not in remedies.REMEDIES

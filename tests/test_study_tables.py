"""The study's Markdown tables: the cell and per-cent formats, and the remedy columns from solver.fields.RUN_EVENTS."""
import importlib

import pytest

from solver import fields
from study import markdown


@pytest.mark.unit
def test_cells_rows_and_per_cent():
    assert markdown.cell("max |u| < 0.01") == "max \\|u\\| < 0.01"
    assert markdown.header("a", "b") == ["| a | b |", "|---|---|"]
    assert markdown.row(1, "x") == "| 1 | x |"
    assert markdown.percent(0.0123) == "+1.2 %"
    assert markdown.percent(-0.0123, 3) == "-1.230 %"
    assert markdown.percent(0.0123, 2, signed=False) == "1.23 %"
    assert markdown.percent(float("nan")) == markdown.percent(None) == "n/a"


def hard_case_row(**remedies):
    row = dict(case="a", run="hard_a", h_min=0.01, dt=0.001, stop_reason="t_max = 1 s reached", runout=0.3,
               runout_change=float("nan"), final_height=0.1, final_height_change=float("nan"),
               max_mass_deviation=1e-4, energy_excess=0.0, wall_time=10.0, non_finite="", passed=True,
               completed=True, finite=True, mass=True, energy=True, fold_cut_area=1e-5)
    return {**row, **remedies}


@pytest.mark.unit
def test_a_remedy_added_to_the_registry_is_a_column_of_the_hard_case_table(monkeypatch):
    from study import hard_cases, remedies

    counts = dict(time_step_cuts=1, relaxed_retries=2, split_moves=0, fold_cuts=3, touchdowns=4)
    assert set(remedies.REMEDIES) >= set(counts) and "restarts" not in remedies.REMEDIES
    assert "fold_cut_area" not in remedies.REMEDIES and remedies.AMOUNTS == {"fold_cuts": "fold_cut_area"}
    text = hard_cases.report_section([hard_case_row(**counts)])
    assert "| time step cuts / relaxed retries / split moves / fold cuts (area) / touchdowns |" in text
    assert " 1 / 2 / 0 / 3 (+0.001 %) / 4 " in text
    try:
        monkeypatch.setitem(fields.RUN_EVENTS, "closed_notches", fields.Field("1", "notches of the front closed"))
        importlib.reload(remedies)
        importlib.reload(hard_cases)
        assert remedies.REMEDIES[-1] == "closed_notches"
        text = hard_cases.report_section([hard_case_row(**counts, closed_notches=5)])
        assert "touchdowns / closed notches |" in text and " 1 / 2 / 0 / 3 (+0.001 %) / 4 / 5 |" in text
        assert "closed notches: notches of the front closed" in text
        assert hard_cases.COLUMN_ATTRS["closed_notches"]["long_name"] == "notches of the front closed"
        assert remedies.remedy_counts({"time_step_cuts": 1}) == dict.fromkeys(remedies.REMEDIES, 0) | {
            "time_step_cuts": 1}
    finally:
        monkeypatch.undo()
        importlib.reload(remedies)
        importlib.reload(hard_cases)
    assert "closed_notches" not in remedies.REMEDIES

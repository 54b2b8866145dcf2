"""The mesh ladders (study.mesh_ladders): their runs, observed orders, the deposit difference, the causes."""
import math

import numpy as np
import pytest

from solver.collapse import energy
from solver.errors import ParameterError
from study import error_bars, ladder_report, mesh_ladders

SECTION = dict(cases={"eta1": {"law": "constant", "eta": 1.0}},
               base={"dt_control": "fixed", "t_max": 0.1},
               ladder=["ladder"],
               sweeps={"ladder": [{"h_min": 0.032, "h_max": 0.064, "dt": 0.004},
                                  {"h_min": 0.016, "h_max": 0.032, "dt": 0.002},
                                  {"h_min": 0.008, "h_max": 0.016, "dt": 0.001}],
                       "half_step": [{"h_min": 0.016, "h_max": 0.032, "dt": 0.001}]})


@pytest.mark.unit
def test_ladder_runs_name_each_setting_once():
    runs, membership = mesh_ladders.ladder_runs(SECTION)
    assert len(runs) == 4
    assert membership["eta1_h16mm-32mm_dt1ms_it1_fixed"] == [("eta1", "half_step", 0)]


@pytest.mark.unit
def test_a_ladder_continued_by_a_sweep_limited_to_some_cases():
    section = dict(SECTION, cases={"eta1": {"law": "constant", "eta": 1.0}, "mu_i": {"law": "mu_i"}},
                   ladder=["ladder", "finest"],
                   sweeps={**SECTION["sweeps"], "finest": {"cases": ["mu_i"], "levels": [
                       {"h_min": 0.004, "h_max": 0.008, "dt": 0.0005}]}})
    runs, membership = mesh_ladders.ladder_runs(section)
    ladders = mesh_ladders.ladders(section, membership)
    assert [runs[name].h_min for name in ladders["mu_i"]] == [0.032, 0.016, 0.008, 0.004]
    assert len(ladders["eta1"]) == 3 and len(runs) == 9
    with pytest.raises(ParameterError, match="sweeps: finest: cases"):
        mesh_ladders.ladder_runs({**section, "sweeps": {**section["sweeps"], "finest": {"cases": ["nope"], "levels": [
            {"h_min": 0.004}]}}})


@pytest.mark.unit
def test_a_level_of_a_sweep_limited_to_some_cases():
    fine = {"h_min": 0.004, "h_max": 0.008, "dt": 0.0005, "remesh_every": 200}
    section = dict(SECTION, cases={"eta1": {"law": "constant", "eta": 1.0}, "mu_i": {"law": "mu_i"}},
                   sweeps={**SECTION["sweeps"], "in_time": [
                       {"h_min": 0.016, "h_max": 0.032, "dt": 0.002, "remesh_every": 50},
                       {"cases": ["mu_i"], "settings": fine}]})
    runs, membership = mesh_ladders.ladder_runs(section)
    in_time = {case: [name for name, roles in membership.items() for c, sweep, _ in roles
                      if c == case and sweep == "in_time"] for case in ("eta1", "mu_i")}
    assert len(in_time["eta1"]) == 1 and [runs[n].remesh_every for n in in_time["mu_i"]] == [50, 200]
    assert membership[in_time["mu_i"][1]] == [("mu_i", "in_time", 1)]
    sub = mesh_ladders.ladder_subsection({**section, "ladder": ["ladder", "in_time"]}, ["eta1"])
    assert sub["sweeps"]["in_time"]["levels"] == [section["sweeps"]["in_time"][0]]     # mu_i's level dropped
    bad = {**section, "sweeps": {**section["sweeps"], "in_time": [{"cases": ["nope"], "settings": fine}]}}
    with pytest.raises(ParameterError, match=r"sweeps: in_time\[0\]: cases.*the sweep's cases"):
        mesh_ladders.ladder_runs(bad)


@pytest.mark.unit
def test_the_common_ratio_of_a_ladder():
    from study.sweeps import common_ratio
    assert common_ratio([0.0132, 0.0066, 0.0033]) == pytest.approx(2.0)
    assert common_ratio([0.0132, 0.0066]) is None and common_ratio([0.0132, 0.0066], levels=2) == pytest.approx(2.0)
    assert common_ratio([0.032, 0.016, 0.012]) is None and common_ratio([0.01, 0.02, 0.04]) is None


@pytest.mark.unit
def test_a_case_named_like_a_scenario_must_be_that_scenario():
    from solver.collapse.scenario import Scenario
    scenarios = {"eta1": Scenario(name="eta1", law="constant", eta=1.0, snapshot_times=(0.1,))}
    mesh_ladders.ladder_runs(SECTION, scenarios=scenarios)            # the same physics: accepted
    scenarios = {"eta1": Scenario(name="eta1", law="constant", eta=1.0, mu_w=0.3)}
    with pytest.raises(ParameterError, match=r"cases: eta1.*mu_w.*differs from the scenario 'eta1'"):
        mesh_ladders.ladder_runs(SECTION, scenarios=scenarios)


@pytest.mark.unit
@pytest.mark.parametrize("levels", [[{"h_min": 0.032, "h_max": 0.064}, {"h_min": 0.016, "h_max": 0.032}],
                                    [{"h_min": 0.032, "h_max": 0.064}, {"h_min": 0.016, "h_max": 0.032},
                                     {"h_min": 0.012, "h_max": 0.024}]])
def test_a_ladder_must_divide_h_min_by_one_ratio_at_three_levels(levels):
    with pytest.raises(ParameterError, match=r"config: mesh_ladders: ladder \['ladder'\]: eta1.*one ratio"):
        mesh_ladders.ladder_runs({**SECTION, "sweeps": {"ladder": levels}})
    with pytest.raises(ParameterError, match="ladder.*must be one of the sweeps"):
        mesh_ladders.ladder_runs({**SECTION, "ladder": ["nope"]})


@pytest.mark.unit
def test_orders_of_a_converging_and_a_diverging_ladder():
    h = 0.0132 / 2.0 ** np.arange(4)
    assert mesh_ladders.orders(0.27 + 40.0 * h ** 2, 2.0) == pytest.approx([2.0, 2.0], abs=1e-9)
    # each difference twice the last (mu(I)'s -1.5, -2.9, -6.1 mm of the 1 ms ladder): order -1
    assert mesh_ladders.orders([0.2719, 0.2704, 0.2674, 0.2614], 2.0) == pytest.approx([-1.0, -1.0], abs=0.03)
    # differences of opposite signs: no order
    assert all(math.isnan(p) for p in mesh_ladders.orders([0.2, 0.21, 0.205], 2.0))
    # the deposit differences are differences already
    assert mesh_ladders.orders([0.004, 0.001], 2.0, differences=True) == pytest.approx([2.0])


def wedge(length, height=0.1):
    return np.array([[(0.0, 0.0), (0.0, height)], [(0.0, height), (length, 0.0)]])


@pytest.mark.unit
def test_the_deposit_difference_of_two_wedges_without_their_tips():
    """h_a = 0.1 (1 - x/0.5), h_b = 0.1 (1 - x/0.55): on x < X = 0.5 (1 - 0.05) (where h_a = 5 mm),
    e = int |h_b - h_a| / int h_b, in closed form."""
    X = 0.5 * (1 - 0.005 / 0.1)
    difference = 0.1 * (1 / 0.5 - 1 / 0.55) * X ** 2 / 2
    area = 0.1 * (X - X ** 2 / (2 * 0.55))
    assert mesh_ladders.deposit_difference(wedge(0.5), wedge(0.55)) == pytest.approx(difference / area, rel=1e-6)
    assert mesh_ladders.deposit_difference(wedge(0.5), wedge(0.5)) == 0.0


def rows_of(values, sweep="ladder", h=(0.032, 0.016, 0.008), ladder=True):
    return [dict(case="c", sweep=sweep, level=k, run=f"{sweep}{k}", ladder=ladder, h_min=h_min, failed=False,
                 wall_time=10.0 * 4 ** k, end_time=0.6, dt=h_min / 8, steps=100 * 2 ** k, remeshes=4,
                 remesh_surface_change=1e-5, initial_area=0.028, stop_reason="at rest (max |u| < 0.005 m/s)", deposit_difference=float("nan") if k == 0 else 0.01 / 4 ** k,
                 **{q: v for q in mesh_ladders.QUANTITIES}) for k, (h_min, v) in enumerate(zip(h, values))]


@pytest.mark.unit
def test_convergence_gives_orders_richardson_and_the_verdict():
    h = np.array([0.032, 0.016, 0.008])
    rows = rows_of(list(0.25 + 30.0 * h ** 2))
    entries = {e["quantity"]: e for e in mesh_ladders.convergence(rows)}
    runout = entries["runout"]
    assert runout["orders"] == pytest.approx([2.0]) and runout["converges"] is True
    assert runout["extrapolated"] == pytest.approx(0.25, abs=1e-12)
    assert runout["relative_error"] == pytest.approx(30.0 * 0.008 ** 2 / (0.25 + 30.0 * 0.008 ** 2), rel=1e-9)
    assert entries["deposit_difference"]["orders"] == pytest.approx([2.0])
    diverging = mesh_ladders.convergence(rows_of([0.2719, 0.2704, 0.2674]))
    assert diverging[0]["converges"] is False
    assert ladder_report.verdicts(diverging)["c"]["diverges"][:1] == ["r_f"]


@pytest.mark.unit
def test_a_sweep_that_refines_the_mesh_is_a_ladder_of_its_own():
    h = np.array([0.032, 0.016, 0.008])
    ladder = rows_of([0.2719, 0.2704, 0.2674])                               # differences grow: diverges
    in_time = rows_of(list(0.25 + 30.0 * h ** 2), sweep="remesh_in_time", ladder=False)      # order 2
    one_mesh = rows_of([0.27, 0.269], sweep="half_step", h=(0.016, 0.008), ladder=False)  # two levels: none
    rows = ladder + in_time + one_mesh
    assert [e["sweep"] for e in mesh_ladders.convergence(rows) if e["quantity"] == "runout"] == [None]
    entries = {(e["sweep"], e["quantity"]): e for e in mesh_ladders.convergence(rows, sweeps=True)}
    assert {sweep for sweep, _ in entries} == {None, "remesh_in_time"}
    assert entries[(None, "runout")]["trend"] == "diverges"
    swept = entries[("remesh_in_time", "runout")]
    assert swept["orders"] == pytest.approx([2.0]) and swept["trend"] == "converges"
    assert swept["extrapolated"] == pytest.approx(0.25, abs=1e-12)
    all_entries = list(entries.values())
    section = ladder_report.report_section(rows, [e for e in all_entries if e["sweep"] is None], [],
                                           sweep_entries=[e for e in all_entries if e["sweep"] is not None])
    line = next(line for line in section.splitlines() if line.startswith("| remesh_in_time | r_f |"))
    assert "| 2.00 |" in line and "| converge |" in line and "0.2500" in line
    failing = rows_of([0.27, 0.268, float("nan")], sweep="in_time_failed", ladder=False)
    failing[-1]["failed"] = True
    entry = next(e for e in mesh_ladders.convergence(ladder + failing, sweeps=True)
                 if e["sweep"] == "in_time_failed" and e["quantity"] == "runout")
    assert entry["failed"] and entry["trend"] is None
    cells = ladder_report._convergence_cells(entry)
    assert cells[2] == "-2.00 mm / -" and cells[4] == "a level failed"


@pytest.mark.unit
def test_a_cause_is_set_beside_the_mesh_difference_at_its_level():
    rows = rows_of([0.27, 0.268, 0.267]) + [dict(rows_of([0.0, 0.2675], sweep="half_step", ladder=False)[1],
                                                 level=0, run="half")]
    changes = mesh_ladders.cause_changes(rows)
    assert len(changes) == 1 and changes[0]["sweep"] == "half_step" and changes[0]["h_min"] == 0.016
    assert changes[0]["runout"] == pytest.approx(0.0005) and changes[0]["runout_mesh"] == pytest.approx(0.001)


@pytest.mark.unit
def test_error_bars_by_richardson_or_the_change_to_the_finest_level():
    h = np.array([0.0132, 0.0066, 0.0033, 0.00165])
    converging = [dict(r, case="c") for r in rows_of(list(0.25 + 30.0 * h ** 2), h=tuple(h))]
    entry = next(e for e in mesh_ladders.convergence(converging) if e["quantity"] == "runout")
    error, method = error_bars.error_bar(entry, 0.0033)
    assert error == pytest.approx(30.0 * 0.0033 ** 2, rel=1e-9) and method.startswith("Richardson over h_min 6.6-1.65")
    diverging = rows_of([0.2719, 0.2704, 0.2674, 0.2614], h=tuple(h))
    entry = next(e for e in mesh_ladders.convergence(diverging) if e["quantity"] == "runout")
    error, method = error_bars.error_bar(entry, 0.0033)
    assert error == pytest.approx(0.006) and "lower bound" in method
    error, method = error_bars.error_bar(entry, 0.00165)
    assert error == pytest.approx(0.006) and "not a bound" in method
    assert error_bars.error_bar(entry, 0.002) is None


@pytest.mark.unit
def test_one_shrinking_pair_after_a_growing_one_gives_no_richardson_error_bar():
    h = (0.0132, 0.0066, 0.0033, 0.00165)
    rows = rows_of([0.1371, 0.1352, 0.1327, 0.1326], h=h)    # eta = 10's ladder: -2.0, -2.4, then -0.1 mm
    entry = next(e for e in mesh_ladders.convergence(rows) if e["quantity"] == "runout")
    assert entry["trend"] == "shrinks_once" and entry["converges"] is False
    error, method = error_bars.error_bar(entry, 0.0033)
    assert error == pytest.approx(0.0001) and method.startswith("shrinking at the last level only")
    assert "lower bound" in method
    rows = rows_of([0.2972, 0.2943, 0.2811, 0.2733], h=h)    # eta = 0.1's: the last change 7.8 mm, not Richardson's
    entry = next(e for e in mesh_ladders.convergence(rows) if e["quantity"] == "runout")
    assert ladder_report._convergence_cells(entry)[-1] == "none (last change 7.80 mm)"


@pytest.mark.unit
def test_the_ladder_table_is_read_back_and_checked(tmp_path):
    import pandas as pd
    path = tmp_path / "table.csv"
    pd.DataFrame(rows_of([0.27, 0.268, 0.267])).to_csv(path, index=False)
    rows = error_bars.read_ladder_table(str(path))
    assert [r["level"] for r in rows] == [0, 1, 2] and all(bool(r["ladder"]) for r in rows)
    pd.DataFrame(rows_of([0.27, 0.268, 0.267])).drop(columns=["runout"]).to_csv(path, index=False)
    with pytest.raises(ParameterError, match=r"--ladder-table.*missing: \['runout'\]"):
        error_bars.read_ladder_table(str(path))


@pytest.mark.unit
def test_trends_and_the_error_bar_of_an_oscillating_ladder():
    assert [mesh_ladders.trend(a, b) for a, b in ((-4.0, -2.0), (2.5, -1.4), (-1.5, -2.9), (0.3, 0.3))] == [
        "converges", "oscillates", "diverges", "diverges"]
    # with the difference before them: converging differences must have shrunk with one sign there too
    assert [mesh_ladders.trend(a, b, before) for before, a, b in ((-8.0, -4.0, -2.0), (-2.0, -2.4, -0.1),
                                                                  (3.0, -4.0, -2.0))] == [
        "converges", "shrinks_once", "shrinks_once"]
    rows = rows_of([0.2123, 0.2148, 0.2134])            # eta = 1's ladder to 3.3 mm: +2.5, then -1.4 mm
    entry = next(e for e in mesh_ladders.convergence(rows) if e["quantity"] == "runout")
    assert entry["trend"] == "oscillates" and entry["converges"] is False
    error, method = error_bars.error_bar(entry, 0.008)
    assert error == pytest.approx(0.0014) and "alternate in sign" in method


@pytest.mark.unit
def test_the_ladders_of_some_cases_alone():
    section = dict(SECTION, cases={"eta1": {"law": "constant", "eta": 1.0}, "mu_i": {"law": "mu_i"}},
                   ladder=["ladder", "finest"],
                   sweeps={**SECTION["sweeps"], "finest": {"cases": ["mu_i"], "levels": [
                       {"h_min": 0.004, "h_max": 0.008, "dt": 0.0005}]}})
    alone = mesh_ladders.ladder_subsection(section, ["eta1"])
    assert list(alone["cases"]) == ["eta1"] and alone["ladder"] == ["ladder"] and list(alone["sweeps"]) == ["ladder"]
    runs, _ = mesh_ladders.ladder_runs(alone)
    whole, _ = mesh_ladders.ladder_runs(section)
    assert len(runs) == 3 and all(whole[name] == run for name, run in runs.items())      # the same runs, by name
    stored = dict(section, snapshot_times=[0.05])              # the states the runs store are kept too
    runs, _ = mesh_ladders.ladder_runs(mesh_ladders.ladder_subsection(stored, ["eta1"]))
    whole, _ = mesh_ladders.ladder_runs(stored)
    assert all(whole[name] == run and run.snapshot_times == (0.05,) for name, run in runs.items())


@pytest.mark.unit
def test_the_energy_table_gives_each_level_the_shares_of_gravity_s_work():
    """solver.collapse.energy.final_shares per level, in per cent of gravity's work; a level archived without
    the budget says so, and a case none of whose levels has one gets no table."""
    assert set(energy.SHARES) < set(energy.SHARE_LABELS)
    rows = rows_of([0.27, 0.268, 0.267])
    assert ladder_report._energy_table(rows) == []
    nan = energy.final_shares({})
    shares = dict(gravity_work=9.9, **{name: 0.0 for name in energy.SHARES})
    shares.update(plastic_dissipation=0.8812, mesh_change=-0.0123)
    for row, budget in zip(rows, (nan, shares, shares)):
        row.update({key if key == "gravity_work" else f"share_{key}": value for key, value in budget.items()})
    lines = ladder_report._energy_table(rows)
    assert "| 32 mm | n/a: archived without the budget |" in lines[5]
    assert lines[6].startswith("| 16 mm | 9.9000 |") and "| 88.12 % |" in lines[6] and "| -1.23 % |" in lines[6]


@pytest.mark.unit
def test_the_maps_are_drawn_at_the_first_stored_time_which_the_section_must_set():
    from study import dissipation_maps
    assert dissipation_maps.map_time({"snapshot_times": [0.3, 0.1]}) == 0.1
    with pytest.raises(ParameterError, match="snapshot_times.*at least one time"):
        dissipation_maps.map_time({"cases": {}}, "quick.yaml: mesh_ladders")

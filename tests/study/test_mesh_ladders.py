"""The mesh ladders (study.mesh_ladders): their runs, observed orders, the deposit difference, the causes."""
import math

import numpy as np
import pytest

from solver.errors import ParameterError
from study import mesh_ladders

SECTION = dict(cases={"eta1": {"law": "constant", "eta": 1.0}},
               base={"dt_control": "fixed", "t_max": 0.1},
               reference="ladder",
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
@pytest.mark.parametrize("levels", [[{"h_min": 0.032, "h_max": 0.064}, {"h_min": 0.016, "h_max": 0.032}],
                                    [{"h_min": 0.032, "h_max": 0.064}, {"h_min": 0.016, "h_max": 0.032},
                                     {"h_min": 0.012, "h_max": 0.024}]])
def test_a_ladder_must_divide_h_min_by_one_ratio_at_three_levels(levels):
    with pytest.raises(ParameterError, match="config: mesh_ladders: sweeps: ladder.*one ratio"):
        mesh_ladders.ladder_runs({**SECTION, "sweeps": {"ladder": levels}})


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


def rows_of(values, sweep="ladder", h=(0.032, 0.016, 0.008), reference=True):
    return [dict(case="c", sweep=sweep, level=k, run=f"{sweep}{k}", reference=reference, h_min=h_min, failed=False,
                 wall_time=10.0 * 4 ** k, deposit_difference=float("nan") if k == 0 else 0.01 / 4 ** k,
                 **{q: v for q in mesh_ladders.QUANTITIES}) for k, (h_min, v) in enumerate(zip(h, values))]


@pytest.mark.unit
def test_convergence_gives_orders_richardson_and_the_verdict():
    h = np.array([0.032, 0.016, 0.008])
    rows = rows_of(list(0.25 + 30.0 * h ** 2))
    entries = {e["quantity"]: e for e in mesh_ladders.convergence(rows, {"reference": "ladder"})}
    runout = entries["runout"]
    assert runout["orders"] == pytest.approx([2.0]) and runout["converges"] is True
    assert runout["extrapolated"] == pytest.approx(0.25, abs=1e-12)
    assert runout["relative_error"] == pytest.approx(30.0 * 0.008 ** 2 / (0.25 + 30.0 * 0.008 ** 2), rel=1e-9)
    assert entries["deposit_difference"]["orders"] == pytest.approx([2.0])
    diverging = mesh_ladders.convergence(rows_of([0.2719, 0.2704, 0.2674]), {"reference": "ladder"})
    assert diverging[0]["converges"] is False
    assert mesh_ladders.verdicts(diverging)["c"][1][:1] == ["r_f"]


@pytest.mark.unit
def test_a_cause_is_set_beside_the_mesh_difference_at_its_level():
    rows = rows_of([0.27, 0.268, 0.267]) + [dict(rows_of([0.0, 0.2675], sweep="half_step", reference=False)[1],
                                                 level=0, run="half")]
    changes = mesh_ladders.cause_changes(rows, {"reference": "ladder"})
    assert len(changes) == 1 and changes[0]["sweep"] == "half_step" and changes[0]["h_min"] == 0.016
    assert changes[0]["runout"] == pytest.approx(0.0005) and changes[0]["runout_mesh"] == pytest.approx(0.001)

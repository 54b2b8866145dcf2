"""The energy budget of a collapse (solver.collapse.energy): gravity's work against the kinetic energy and
the dissipations, step by step, on the coarse collapse of tests/coarse_collapse.py."""

import numpy as np
import pytest

from coarse_collapse import COARSE
from solver.alg.power import double_contraction
from solver.collapse.energy import DISSIPATIONS, budget, dissipation_area
from solver.collapse.scenario import Scenario
from solver.collapse.simulation import CollapseSimulation
from solver.errors import ParameterError
from solver.fields import POWER_SERIES, TIME_SERIES


def test_double_contraction_is_the_full_tensor_product():
    rng = np.random.default_rng(3)
    A, B = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    full = lambda T: np.array([[T[0], T[2]], [T[2], T[1]]])   # (xx, yy, xy) -> 2 x 2
    expected = [np.sum(full(a) * full(b)) for a, b in zip(A, B)]
    np.testing.assert_allclose(double_contraction(A, B), expected, rtol=1e-14)


def test_every_rate_is_a_recorded_series(coarse_run):
    assert set(POWER_SERIES) <= set(TIME_SERIES)
    for name in POWER_SERIES:
        assert len(coarse_run.time_series[name]) == coarse_run.metrics["steps"]


def test_the_budget_closes_step_by_step(coarse_run):
    """Gravity's work = E_k + the dissipations - the mesh's change of E_k, to the forces the ALG leaves
    unbalanced at residual_tol 1e-2: measured 0.07 % of gravity's work at most (2026-12-21); bound 0.3 %.
    A wrong factor of any term breaks it: the smallest, backward Euler's, is 1.1 % of the work."""
    b = budget(coarse_run.time_series)
    work = b["gravity_work"][-1]
    assert work > 0
    assert np.max(np.abs(b["unbalanced"])) < 3e-3 * work
    assert b["time_discretisation_dissipation"][-1] > 10 * np.max(np.abs(b["unbalanced"]))


def test_dissipations_are_not_negative(coarse_run):
    """Each rate >= 0 up to the unbalanced forces (measured: the friction rates down to -1.4e-5 of the
    largest gravity power, in the stick steps); bound 1e-4."""
    scale = np.max(coarse_run.time_series["gravity_power"])
    for name in DISSIPATIONS:
        assert np.min(coarse_run.time_series[name]) > -1e-4 * scale, name


def test_the_mesh_move_releases_what_gravity_works(coarse_run):
    """E_p(0) - E_p(t) of the moved P1 mesh against the P2 velocity's work: 2.9 % apart on this 2-4 cm mesh
    (measured 2026-12-21); bound 5 %."""
    b = budget(coarse_run.time_series)
    assert abs(b["geometric"][-1]) < 0.05 * b["released"][-1]


def test_backward_euler_dissipates_in_proportion_to_the_step():
    """rho |u^k - u^(k-1)|^2 / (2 dt) ~ rho dt |a|^2 / 2: halving the step halves backward Euler's
    dissipated energy (first order), over the first 0.06 s of the coarse collapse (measured 2026-12-21: ratios
    0.49 for 2 -> 1 ms and 0.52 for 1 -> 0.5 ms); bound 0.5 +- 0.1."""
    energies = []
    for dt in (2e-3, 1e-3):
        scenario = Scenario(**dict(COARSE, dt=dt, t_max=0.06, snapshot_times=[]))
        run = CollapseSimulation(scenario).run()
        energies.append(budget(run.time_series)["time_discretisation_dissipation"][-1])
    assert energies[1] / energies[0] == pytest.approx(0.5, abs=0.1)


def test_dissipation_area_is_the_smallest_area_holding_the_fraction():
    """Four cells of areas 0.5, 0.5, 1, 1 m^2 and densities 2 ||sigma'|| ||D|| = 8, 2, 1, 0 W/m^3 hold
    4, 1, 1 and 0 W/m of a 6 W/m rate: half of it is in the first cell (0.5 m^2), 90 % needs three (2 m^2),
    and all of it too (the idle cell is left out)."""
    x = np.array([0.0, 1.0, 0.0, 2.0, 1.0, 4.0, 2.0, 6.0, 4.0])
    y = np.array([0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0])
    triangles = np.array([[0, 1, 2], [1, 3, 4], [3, 5, 6], [5, 7, 8]])
    snapshot = dict(x=x, y=y, triangles=triangles,
                    face=dict(stress_norm=np.array([4.0, 1.0, 0.5, 0.0]), strain_rate_norm=np.ones(4)))
    assert dissipation_area(snapshot, 0.5) == pytest.approx((0.5, 6.0), rel=1e-14)
    assert dissipation_area(snapshot, 0.9) == pytest.approx((2.0, 6.0), rel=1e-14)
    assert dissipation_area(snapshot, 1.0) == pytest.approx((2.0, 6.0), rel=1e-14)
    # the order of the cells does not matter
    shuffled = dict(snapshot, triangles=triangles[::-1],
                    face=dict(stress_norm=np.array([0.0, 0.5, 1.0, 4.0]), strain_rate_norm=np.ones(4)))
    assert dissipation_area(shuffled, 0.5) == pytest.approx((0.5, 6.0), rel=1e-14)
    with pytest.raises(ParameterError, match="fraction"):
        dissipation_area(snapshot, 0.0)

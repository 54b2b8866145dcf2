"""The speed-against-error machinery: the matrix form of the ALG right-hand side, Anderson mixing, the sweep."""
import math

import numpy as np

import pytest
from dolfinx import fem

from solver import AlgorithmSettings, Rheology

from solver.verification import exact
from solver.alg.acceleration import AndersonAcceleration
from solver.collapse.simulation import CollapseSimulation
from solver.errors import ParameterError
from solver.verification.layers import uniform_layer_problem
from solver.collapse.scenario import Scenario
from study import speed_vs_error
from solver.alg.forms import strain_rate_components


@pytest.mark.verification
def test_matrix_right_hand_side_and_strain_rate_equal_the_forms():
    """The iteration applies (31)'s multiplier terms and u -> D(u) as matrices: equal to the UFL forms to round-off."""
    s = Scenario(name="c", law="mu_i", h_min=0.01, h_max=0.02, dt=2e-3, t_max=0.02, snapshot_times=())
    sim = CollapseSimulation(s)
    for _ in range(5):
        sim.step()
    p = sim.problem
    p.update_geometry()
    p.sigma_dev.x.array[:] += np.random.default_rng(0).normal(0, 50, p.sigma_dev.x.array.shape)
    p.forms.assemble_fixed_rhs()
    p._solve_stokes_step()
    reference = p.assembled_rhs()
    assert np.abs(p.operator.b_raw.array - reference).max() <= 1e-12 * np.abs(reference).max()
    D = fem.Function(p.Q)
    D.interpolate(fem.Expression(strain_rate_components(p.u), p.Q.element.interpolation_points()))
    assert np.abs(D.x.array - p._D_nodes.x.array).max() <= 1e-12 * np.abs(D.x.array).max()
    P = fem.Function(p.Qs)
    P.interpolate(fem.Expression(p.p, p.Qs.element.interpolation_points()))
    assert np.abs(P.x.array - p._p_nodes.x.array).max() <= 1e-12 * np.abs(P.x.array).max()


@pytest.mark.verification
@pytest.mark.parametrize("r", [1.0, 10.0])
def test_anderson_reaches_the_exact_drucker_prager_layer_in_fewer_iterations(r):
    """Same fixed point (the exact layer velocity within 1e-5), at most a third of the plain ALG2 iterations."""
    H, theta, rho, g, eta = 0.1, 30.0, 1550.0, 9.81, 1.0
    results = {}
    for accelerator in ("none", "anderson"):
        p = uniform_layer_problem(Rheology(law="constant", eta=eta, mu_s=0.48), theta, H, 8, 16,
                                  AlgorithmSettings(r=r, tol=1e-6, accelerator=accelerator), length=H / 2,
                                  rho=rho, g=g)
        result = p.solve()
        xy = p.V.tabulate_dof_coordinates()[:, :2]
        u_exact = exact.drucker_prager_layer(xy[:, 1], H, np.deg2rad(theta), rho, g, eta, 0.48)
        error = np.abs(p.u.x.array.reshape(-1, 2)[:, 0] - u_exact).max() / u_exact.max()
        results[accelerator] = (result.iterations, error)
        assert error < 1e-5, (accelerator, error)
    assert results["anderson"][0] <= results["none"][0] / 3, results


@pytest.mark.unit
def test_anderson_solves_a_slow_linear_contraction_like_gmres():
    """On z = A z + b with spectral radius 0.99 (plain iteration: ~2000 steps to 1e-9), depth >= dim converges at once."""
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    A = Q @ np.diag([0.99, 0.9, 0.5, -0.3, 0.1, 0.0]) @ Q.T
    b = rng.normal(size=6)
    z_star = np.linalg.solve(np.eye(6) - A, b)
    mixing, z = AndersonAcceleration(depth=6), np.zeros(6)
    for n in range(1, 30):
        z = mixing.update(z, A @ z + b)
        if np.linalg.norm(z - z_star) < 1e-9 * np.linalg.norm(z_star):
            break
    assert n <= 9, n


@pytest.mark.unit
def test_anderson_rejects_a_bad_depth():
    with pytest.raises(ParameterError, match="anderson_depth"):
        AndersonAcceleration(depth=0)
    with pytest.raises(ParameterError, match="accelerator"):
        Scenario(accelerator="fista")


@pytest.mark.unit
def test_richardson_recovers_order_and_limit():
    h = np.array([4.0, 2.0, 1.0]) * 1e-3
    order, limit, error = speed_vs_error.richardson(list(0.25 + 3e3 * h ** 2), 2.0)
    assert order == pytest.approx(2.0, abs=1e-9)
    assert limit == pytest.approx(0.25, abs=1e-12)
    assert error == pytest.approx(3e3 * 1e-6, rel=1e-9)
    order, limit, error = speed_vs_error.richardson([1.0, 1.1, 1.05], 2.0)   # not monotone
    assert math.isnan(order) and limit == 1.05 and error == pytest.approx(0.05)


SECTION = dict(cases={"eta1": {"law": "constant", "eta": 1.0}}, base={"h_min": 0.02, "h_max": 0.04, "t_max": 0.1},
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


@pytest.mark.verification
def test_a_failed_run_is_archived_with_its_cause(tmp_path):
    """A sweep keeps a failing setting as a result: what was computed, stop_reason 'failed: <cause>'."""
    from solver.io.archive import open_result, write_result
    from solver.collapse.simulation import SimulationError

    s = Scenario(name="short_bed", law="constant", eta=1.0, h_min=0.02, h_max=0.04, dt=2e-3, t_max=0.5,
                 bed_length=0.23, snapshot_times=(0.02,))
    simulation = CollapseSimulation(s)
    with pytest.raises(SimulationError, match="reached the end of the bed") as failure:
        simulation.run()
    result = simulation.partial_result(str(failure.value))
    assert result.stop_reason.startswith("failed: scenario 'short_bed', step ")
    assert len(result.time_series["time"]) == simulation.k and len(result.snapshots) == 2
    write_result(result, str(tmp_path / "failed.nc"))
    ds = open_result(str(tmp_path / "failed.nc"))
    assert ds.attrs["stop_reason"] == result.stop_reason
    assert float(ds["front_position"][-1]) >= 0.23 - 0.02


@pytest.mark.verification
def test_courant_control_takes_doubling_steps_on_the_grid_of_dt():
    """dt_control courant: steps 2^j dt <= dt_max, at most doubling, Courant-limited, on the grid, fewer than fixed."""
    s = Scenario(law="constant", eta=1.0, h_min=0.02, h_max=0.04, dt=1e-3, min_iterations=20, t_max=0.3,
                 snapshot_times=(0.05, 0.25), dt_control="courant", courant=0.25, dt_max=0.004)
    result = CollapseSimulation(s).run()
    ts = result.time_series
    multiples = ts["dt"] / s.dt
    assert np.allclose(multiples, np.round(multiples)) and set(np.round(multiples)) <= {1, 2, 4}
    assert np.all(multiples[1:] <= 2 * multiples[:-1] + 1e-9)
    grid = ts["time"] / s.dt
    assert np.allclose(grid, np.round(grid), atol=1e-6) and ts["time"][-1] == pytest.approx(s.t_max)
    speed = np.maximum(ts["max_speed"][:-1], np.where(ts["time"][:-1] < s.gate_lift_time - s.dt, s.gate_speed, 0))
    bigger = multiples[1:] > 1
    assert np.all(ts["dt"][1:][bigger] * speed[bigger] <= s.courant * s.h_min * (1 + 1e-9))
    assert ts["dt"][0] == pytest.approx(2e-3)        # the gate speed limits the first step: 0.25 x 2 cm / 2.3 m/s
    assert result.metrics["steps"] == len(ts["time"]) < 0.5 * s.t_max / s.dt
    assert [snap.time for snap in result.snapshots][:2] == pytest.approx([0.05, 0.25], abs=4e-3)
    with pytest.raises(ParameterError, match=r"dt_max = 0.0005: must be >= dt = 0.001 s"):
        Scenario(dt_control="courant", dt_max=5e-4)
    with pytest.raises(ParameterError, match=r"dt_control = 'cfl': must be one of \('fixed', 'courant'\)"):
        Scenario(dt_control="cfl")

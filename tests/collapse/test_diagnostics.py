"""solver.collapse.diagnostics: the time the front stops, and the surface height at the wall."""
import numpy as np
import pytest

from solver.collapse.diagnostics import front_stop_time


@pytest.mark.verification
def test_front_stop_time_from_a_known_front():
    t = np.arange(0, 1.0, 1e-3)
    front = np.where(t < 0.6, 0.2 + 0.5 * t, 0.5)
    assert front_stop_time(t, front, threshold=0.01, window=0.02) == pytest.approx(0.6, abs=2e-3)


@pytest.mark.verification
def test_front_stop_time_measures_its_window_in_seconds_when_the_steps_vary():
    """1 ms steps to 0.5 s, then 4 ms (the Courant control's): a front at 12 mm/s that stops dead at 0.7 s
    is faster than 10 mm/s over a 20 ms window until the window starts 20 ms x 10/12 before 0.7 s."""
    t = np.concatenate([np.arange(0.0, 0.5, 1e-3), np.arange(0.5, 1.0 + 1e-9, 4e-3)])
    front = 0.2 + 0.012 * np.minimum(t, 0.7)
    expected = 0.7 - 0.02 * 0.01 / 0.012
    assert front_stop_time(t, front, threshold=0.01, window=0.02) == pytest.approx(expected, abs=4e-3)


@pytest.mark.unit
@pytest.mark.parametrize("wall_x", [0.0, 1e-22, 3e-10])
def test_the_surface_height_at_the_wall_sees_wall_nodes_moved_by_round_off(wall_x):
    from dolfinx.mesh import create_rectangle
    from mpi4py import MPI

    from solver.collapse.diagnostics import surface_profile
    mesh = create_rectangle(MPI.COMM_SELF, [np.array([0.0, 0.0]), np.array([0.2, 0.14])], [10, 7])
    x = mesh.geometry.x
    x[x[:, 0] < 1e-12, 0] = wall_x      # the sticky-bed runs end with their wall nodes at x ~ 1e-22 m
    h = surface_profile(mesh, np.array([0.0, 0.1, 0.2]))
    assert h == pytest.approx([0.14, 0.14, 0.14], abs=1e-12)

"""The free surface as the upper envelope of boundary edges, and the runout at a thickness (solver.mesh.envelope)."""
import math

import numpy as np
import pytest

from solver.mesh.envelope import last_above, upper_envelope


def polyline(points):
    """Edges (K, 2, 2) of the open polyline through ``points``."""
    points = np.asarray(points, float)
    return np.stack([points[:-1], points[1:]], axis=1)


#: a wedge deposit: the wall from (0, 0) to (0, 0.1), the free surface down to (0.5, 0)
WEDGE = polyline([(0.0, 0.0), (0.0, 0.1), (0.5, 0.0)])


@pytest.mark.unit
def test_the_envelope_of_a_wedge_is_its_height():
    x = np.linspace(0.0, 0.6, 13)
    assert upper_envelope(WEDGE, x) == pytest.approx(np.maximum(0.1 * (1 - x / 0.5), 0.0), abs=1e-15)


@pytest.mark.unit
@pytest.mark.parametrize("threshold, expected", [(0.02, 0.4), (0.001, 0.495), (0.0999, 0.0005)])
def test_the_runout_at_a_thickness_is_exact_on_a_straight_surface(threshold, expected):
    """h = 0.1 (1 - x / 0.5) > t up to x = 0.5 (1 - t / 0.1), to round-off, not to a grid spacing."""
    assert last_above(WEDGE, threshold) == pytest.approx(expected, abs=1e-12)


@pytest.mark.unit
def test_an_overhang_and_a_detached_thin_layer():
    """The top of an overhang counts; a layer thinner than the threshold beyond the front does not."""
    edges = np.concatenate([polyline([(0.0, 0.0), (0.0, 0.1), (0.3, 0.05), (0.35, 0.02), (0.32, 0.0)]),
                            polyline([(0.4, 0.0), (0.4, 0.001), (0.6, 0.001), (0.6, 0.0)])])
    # at x = 0.34 the upper edge (0.3, 0.05)-(0.35, 0.02) is at 0.026 m, the overhang's lower edge at 0.0133 m
    assert upper_envelope(edges, [0.34])[0] == pytest.approx(0.026, abs=1e-12)
    assert last_above(edges, 0.01) == pytest.approx(0.35, abs=1e-12)
    assert last_above(edges, 0.002) == pytest.approx(0.35, abs=1e-12)      # the 1 mm layer beyond is thinner
    assert last_above(edges, 0.0005) == pytest.approx(0.6, abs=1e-12)
    assert math.isnan(last_above(edges, 0.2))


@pytest.mark.unit
def test_the_distance_of_two_wedge_surfaces():
    """h_a = 0.1 (1 - x/0.5), h_b = 0.1 (1 - x/0.6): int |h_b - h_a| dx and int h_b dx = 0.03 in closed form (the
    trapezoidal rule on a 0.1 mm grid is exact but in the cell of h_a's tip at x = 0.5)."""
    from solver.mesh.envelope import surface_distance
    a, b = polyline([(0.0, 0.0), (0.0, 0.1), (0.5, 0.0)]), polyline([(0.0, 0.0), (0.0, 0.1), (0.6, 0.0)])
    # |h_b - h_a| = 0.1 x (1/0.5 - 1/0.6) on [0, 0.5], then h_b on [0.5, 0.6]
    expected = 0.1 * (2 - 1 / 0.6) * 0.5 ** 2 / 2 + 0.1 * (0.1 / 0.6) * 0.1 / 2
    difference, area = surface_distance(a, b, 1e-4)
    assert difference == pytest.approx(expected, rel=1e-6) and area == pytest.approx(0.03, rel=1e-9)
    difference, area = surface_distance(a, b, 1e-4, end=0.25)
    assert difference == pytest.approx(0.1 * (2 - 1 / 0.6) * 0.25 ** 2 / 2, rel=1e-6)

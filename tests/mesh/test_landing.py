"""Unit tests of the landing of an overhang on the bed (solver.mesh.landing), on polygons."""
import numpy as np
import pytest

from solver.mesh.geometry import polygon_area
from solver.mesh.landing import keep_area, land_overhangs, slide_contact_points
from solver.mesh.tags import BED, FREE_SURFACE, WALL

TOLERANCE = 1e-9
H = 0.01          # the mesh size (m)


def column_with_front(front):
    """A column 0.05 m high on the bed from x = 0 to the contact point (1, 0), then the free surface ``front``
    (vertices after the contact point), the top back to the wall and the wall down: counter-clockwise."""
    points = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], *front, [0.5, 0.05], [0.0, 0.05]])
    kinds = np.full(len(points), FREE_SURFACE)
    kinds[:2] = BED
    kinds[-1] = WALL
    return points, kinds


OVERHANG = [[1.05, 0.004], [1.10, 0.006], [1.12, 0.02], [1.0, 0.05]]


def assert_fills_the_pocket(landing, points, pocket):
    """The landing filled the polygon ``pocket`` (its area, to round-off) and cut nothing off."""
    area = polygon_area(np.array(pocket))
    assert landing.filled_area == pytest.approx(area, rel=1e-12)
    assert polygon_area(landing.points) - polygon_area(points) == pytest.approx(area, rel=1e-12)


def test_an_overhang_within_the_mesh_size_of_the_bed_lands_and_the_contact_point_moves_forward():
    points, kinds = column_with_front(OVERHANG)
    landing = land_overhangs(points, kinds, H, TOLERANCE)
    assert landing.landed == 2
    bed = landing.points[np.flatnonzero(landing.kinds == BED)]
    bed_ends = np.roll(landing.points, -1, axis=0)[np.flatnonzero(landing.kinds == BED)]
    # the contact point (end of the bed) was at x = 1; now it is the foot of the last landed vertex, x = 1.10
    assert max(bed[:, 0].max(), bed_ends[:, 0].max()) == pytest.approx(1.10, abs=1e-3)
    assert np.all(np.abs(np.vstack([bed, bed_ends])[:, 1]) == 0.0)
    # that vertex stays (a face 6 mm high above its foot); the one before it is inside the material
    assert np.min(np.linalg.norm(landing.points - [1.10, 0.006], axis=1)) < 1e-3
    assert np.min(np.linalg.norm(landing.points - [1.05, 0.004], axis=1)) > 1e-3
    # the area filled: the pocket between the bed and the landed underside
    assert_fills_the_pocket(landing, points, [[1.0, 0.0], [1.10, 0.0], [1.10, 0.006], [1.05, 0.004]])


def test_the_area_a_landing_filled_is_given_back_by_an_offset_far_below_the_mesh_size():
    points, kinds = column_with_front(OVERHANG)
    landing = land_overhangs(points, kinds, H, TOLERANCE)
    kept = keep_area(landing.points, landing.kinds, polygon_area(points))
    assert polygon_area(kept) == pytest.approx(polygon_area(points), rel=1e-12)
    # the free-surface vertices between free-surface segments move by one offset: the pocket's 3.5e-4 m^2
    # over the 0.87 m of free surface around them; the bed and the wall do not move
    moved = np.linalg.norm(kept - landing.points, axis=1)
    free = (landing.kinds == FREE_SURFACE) & (np.roll(landing.kinds, 1) == FREE_SURFACE)
    assert moved[free].max() == pytest.approx(landing.filled_area / 0.87, rel=0.1)
    assert moved[free].max() < 0.05 * H
    assert np.all(moved[~free] == 0.0)


def test_a_front_without_an_overhang_does_not_change():
    wedge = [[0.99, 0.004], [0.9, 0.02], [0.7, 0.05]]
    points, kinds = column_with_front(wedge)
    landing = land_overhangs(points, kinds, H, TOLERANCE)
    assert landing.landed == 0 and landing.filled_area == 0.0
    assert np.array_equal(landing.points, points) and np.array_equal(landing.kinds, kinds)


def test_an_overhang_higher_than_the_mesh_size_does_not_land():
    points, kinds = column_with_front([[1.02, 0.015], [1.05, 0.03], [1.0, 0.05]])
    assert land_overhangs(points, kinds, H, TOLERANCE).landed == 0


def test_an_air_pocket_the_overhang_closed_on_the_bed_lands_whatever_its_height():
    # the underside rises to 2.5 cm (2.5 mesh sizes) and comes back down onto the bed at x = 1.2
    points, kinds = column_with_front([[1.05, 0.015], [1.10, 0.025], [1.2, 0.0], [1.25, 0.02], [1.0, 0.05]])
    landing = land_overhangs(points, kinds, H, TOLERANCE)
    assert landing.landed == 3
    # the pocket: under (1.05, 0.015), (1.10, 0.025) down to (1.2, 0)
    assert_fills_the_pocket(landing, points, [[1.0, 0.0], [1.2, 0.0], [1.10, 0.025], [1.05, 0.015]])


def test_the_landing_does_not_depend_on_where_the_loop_starts():
    points, kinds = column_with_front(OVERHANG)
    reference = land_overhangs(points, kinds, H, TOLERANCE)
    for shift in range(len(points)):
        landing = land_overhangs(np.roll(points, shift, axis=0), np.roll(kinds, shift), H, TOLERANCE)
        assert landing.landed == reference.landed
        assert landing.filled_area == pytest.approx(reference.filled_area, rel=1e-12)
        assert polygon_area(landing.points) == pytest.approx(polygon_area(reference.points), rel=1e-12)


def test_a_one_segment_overhang_lands_by_sliding_the_contact_point_to_the_foot_of_its_vertex():
    # the common case needs no remesh: the same vertices, the contact point slid along the bed
    points, kinds = column_with_front([[1.05, 0.004], [1.10, 0.02], [1.0, 0.05]])
    slid = slide_contact_points(points, kinds, H, TOLERANCE)
    assert slid.landed == 1
    assert slid.points.shape == points.shape and np.array_equal(slid.kinds, kinds)
    assert np.array_equal(slid.points[2], [1.05, 0.0])
    assert np.array_equal(np.delete(slid.points, 2, axis=0), np.delete(points, 2, axis=0))
    assert slid.filled_area == pytest.approx(0.5 * 0.05 * 0.004, rel=1e-12)
    assert slid.filled_area == pytest.approx(land_overhangs(points, kinds, H, TOLERANCE).filled_area, rel=1e-12)


def test_an_overhang_of_several_landing_vertices_or_a_closed_pocket_needs_the_remesh():
    for front in (OVERHANG, [[1.05, 0.015], [1.10, 0.025], [1.2, 0.0], [1.25, 0.02], [1.0, 0.05]]):
        points, kinds = column_with_front(front)
        assert land_overhangs(points, kinds, H, TOLERANCE).landed >= 2
        assert slide_contact_points(points, kinds, H, TOLERANCE) is None
    points, kinds = column_with_front([[0.99, 0.004], [0.9, 0.02], [0.7, 0.05]])
    assert slide_contact_points(points, kinds, H, TOLERANCE).landed == 0

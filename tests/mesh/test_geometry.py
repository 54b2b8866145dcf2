"""solver.mesh.geometry: the pairs of crossing segments of a closed polygon."""
import numpy as np
import pytest

from solver.mesh import geometry


@pytest.mark.unit
@pytest.mark.parametrize("polygon, pairs", [
    ([[0, 0], [1, 0], [1, 1], [0, 1]], []),                                    # square
    ([[0, 0], [1, 1], [1, 0], [0, 1]], [[0, 2]]),                              # bow tie
    ([[0, 0], [2, 0], [2, 1], [1, 0], [0, 1]], [[0, 2], [0, 3]]),              # a vertex on a segment
    ([[0, 0], [3, 0], [3, 1], [2, 1], [2, 1e-9], [1, 1e-9], [1, 1], [0, 1]], []),  # a notch 1 nm off the bed
    ([[0, 0], [3, 0], [3, 1], [2, 1], [2, 0], [1, 0], [1, 1], [0, 1]], [[0, 3], [0, 4], [0, 5]]),  # onto the bed
], ids=["square", "bow tie", "touching vertex", "near miss", "collinear overlap"])
def test_crossing_segments_of_a_closed_polygon(polygon, pairs):
    found = geometry.crossing_segments(np.array(polygon, dtype=float))
    assert sorted(map(list, found)) == pairs

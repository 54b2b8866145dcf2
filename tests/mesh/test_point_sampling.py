"""solver.sample / solver.sample_line: values of a function at points, NaN outside the mesh."""
import numpy as np
import pytest
from dolfinx import fem

from solver import ParameterError, meshes, sample, sample_line
from solver.mesh.transfer import PointLocator

pytestmark = pytest.mark.unit


def quadratic(x):
    """A quadratic that P2 represents exactly: q(x, y) = 1 + 2x - 3y + x^2 - 4xy + 5y^2 / 2."""
    return 1.0 + 2.0 * x[0] - 3.0 * x[1] + x[0] ** 2 - 4.0 * x[0] * x[1] + 2.5 * x[1] ** 2


@pytest.fixture(scope="module")
def mesh():
    return meshes.rectangle(2.0, 1.0, 6, 3)[0]


@pytest.fixture(scope="module")
def p2_quadratic(mesh):
    f = fem.Function(fem.FunctionSpace(mesh, ("Lagrange", 2)))
    f.interpolate(quadratic)
    return f


def test_a_p2_quadratic_is_reproduced_to_round_off_at_random_and_boundary_points(mesh, p2_quadratic):
    rng = np.random.default_rng(18)
    inside = rng.uniform([0.0, 0.0], [2.0, 1.0], size=(200, 2))
    boundary = np.array([[0.0, 0.0], [2.0, 1.0], [0.0, 0.37], [1.3, 1.0], [2.0, 0.5], [0.77, 0.0]])
    points = np.vstack([inside, boundary])
    values = sample(p2_quadratic, points)
    assert values.shape == (len(points), 1)
    np.testing.assert_allclose(values[:, 0], quadratic(points.T), rtol=0, atol=1e-12)


def test_points_outside_the_mesh_are_nan_and_the_others_unchanged(mesh, p2_quadratic):
    points = np.array([[0.5, 0.5], [-0.01, 0.5], [2.0 + 1e-6, 0.2], [1.0, 1.5], [1.5, 0.25]])
    values = sample(p2_quadratic, points)
    outside = np.array([False, True, True, True, False])
    assert np.all(np.isnan(values[outside]))
    np.testing.assert_allclose(values[~outside, 0], quadratic(points[~outside].T), atol=1e-12)


def test_vector_and_tensor_fields_give_one_column_per_component_and_one_point_a_2d_row(mesh):
    V = fem.VectorFunctionSpace(mesh, ("Lagrange", 2))
    u = fem.Function(V)
    u.interpolate(lambda x: np.stack([x[0] * x[1], 1.0 - x[0] ** 2]))
    values = sample(u, [0.3, 0.6])                       # one point, (2,)
    assert values.shape == (1, 2)
    np.testing.assert_allclose(values, [[0.18, 0.91]], atol=1e-12)
    T = fem.Function(fem.VectorFunctionSpace(mesh, ("DG", 1), dim=3))
    T.interpolate(lambda x: np.stack([x[0], x[1], x[0] + x[1]]))
    values = sample(T, np.array([[0.3, 0.6, 0.0], [1.9, 0.1, 0.0]]))   # (n, 3) points
    np.testing.assert_allclose(values, [[0.3, 0.6, 0.9], [1.9, 0.1, 2.0]], atol=1e-12)


def test_a_line_profile_has_n_equally_spaced_points_including_its_ends(mesh, p2_quadratic):
    locator = PointLocator(mesh)
    points, values = sample_line(p2_quadratic, (1.0, 0.0), (1.0, 1.0), 11, locator=locator)
    np.testing.assert_allclose(points, np.column_stack([np.ones(11), np.linspace(0.0, 1.0, 11)]), atol=1e-15)
    np.testing.assert_allclose(values[:, 0], quadratic(points.T), atol=1e-12)
    # a line leaving the mesh: NaN beyond x = 2
    points, values = sample_line(p2_quadratic, (1.5, 0.5), (2.5, 0.5), 5)
    assert np.isnan(values[3:, 0]).all() and not np.isnan(values[:3, 0]).any()


@pytest.mark.parametrize("points, key", [
    (np.zeros((4, 4)), "points"),
    (np.zeros((2, 2, 2)), "points"),
    ([[0.1, np.nan]], "points"),
    ([[0.1, 0.1, 1.0]], r"points\[:, 2\]"),
])
def test_malformed_points_are_refused_naming_the_key(p2_quadratic, points, key):
    with pytest.raises(ParameterError, match=key):
        sample(p2_quadratic, points)


def test_a_locator_of_another_mesh_and_a_short_line_are_refused(p2_quadratic):
    other = PointLocator(meshes.rectangle(1.0, 1.0, 2, 2)[0])
    with pytest.raises(ParameterError, match="locator = 'PointLocator': must be a PointLocator of the function's mesh"):
        sample(p2_quadratic, [[0.1, 0.1]], locator=other)
    with pytest.raises(ParameterError, match="n = 1: must be an integer >= 2"):
        sample_line(p2_quadratic, (0.0, 0.0), (1.0, 0.0), 1)


def test_the_closest_cell_of_a_point_outside_is_at_the_smallest_distance_of_any_cell():
    # a mesh of 3 x 5 cell rows with its boundary vertices moved in and out, so that cells of very
    # different sizes meet the boundary (the closest cell is then not the one of the nearest midpoint)
    from dolfinx import geometry
    mesh = meshes.rectangle(1.0, 1.0, 5, 3)[0]
    x = mesh.geometry.x
    rng = np.random.default_rng(7)
    x[:, :2] += 0.06 * rng.uniform(-1.0, 1.0, (len(x), 2))
    X, Y = np.meshgrid(np.linspace(-0.4, 1.4, 37), np.linspace(-0.4, 1.4, 37), indexing="ij")
    points = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    locator = PointLocator(mesh)
    outside = locator.containing_cells(points) < 0
    cells = locator.cells(points)

    def distance(cell, point):
        return np.linalg.norm(geometry.compute_distance_gjk(x[mesh.geometry.dofmap.links(cell)], point))

    all_cells = range(mesh.topology.index_map(2).size_local)
    excess = [distance(cell, p) - min(distance(c, p) for c in all_cells)
              for cell, p in zip(cells[outside], points[outside])]
    assert outside.sum() > 600
    assert max(excess) <= 1e-12

"""The matrix form of the ALG right-hand side and of u -> D(u), against the UFL forms."""
import numpy as np
import pytest
from dolfinx import fem

from solver.alg.forms import strain_rate_components
from solver.collapse.scenario import Scenario
from solver.collapse.simulation import CollapseSimulation


@pytest.mark.verification
def test_matrix_right_hand_side_and_strain_rate_equal_the_forms():
    """The iteration applies (31)'s multiplier terms and u -> D(u) as matrices: equal to the UFL forms to round-off.

    During a solve sigma' and gamma are held at the points of the local step, so the
    matrix right-hand side is compared with the form of their DG1 (vertex) values."""
    s = Scenario(name="c", law="mu_i", h_min=0.01, h_max=0.02, dt=2e-3, t_max=0.02, snapshot_times=())
    sim = CollapseSimulation(s)
    for _ in range(5):
        sim.step()
    p = sim.problem
    p.update_geometry()
    p.sigma_dev.x.array[:] += np.random.default_rng(0).normal(0, 50, p.sigma_dev.x.array.shape)
    p.forms.assemble_fixed_rhs()
    reference = p.assembled_rhs()
    p._multipliers_at_points(True)
    p.step_solver.stokes_step()
    p._multipliers_at_points(False)
    assert np.abs(p.operator.b_raw.array - reference).max() <= 1e-12 * np.abs(reference).max()
    D = fem.Function(p.Q)
    D.interpolate(fem.Expression(strain_rate_components(p.u), p.Q.element.interpolation_points()))
    D_points = p.dg1.point_values(D.x.array.reshape(-1, 3)).ravel()
    assert np.abs(D_points - p._D_nodes.x.array).max() <= 1e-12 * np.abs(D.x.array).max()
    P = fem.Function(p.Qs)
    P.interpolate(fem.Expression(p.p, p.Qs.element.interpolation_points()))
    assert np.abs(p.dg1.point_values(P.x.array) - p._p_nodes.x.array).max() <= 1e-12 * np.abs(P.x.array).max()


@pytest.mark.unit
def test_the_points_of_the_local_step_hold_a_linear_field_exactly():
    """Values at the three points of the degree-2 rule and vertex values map to each other exactly (per cell)."""
    from solver.alg.forms import _GAUSS_TO_VERTEX, _VERTEX_TO_GAUSS
    np.testing.assert_allclose(_GAUSS_TO_VERTEX @ _VERTEX_TO_GAUSS, np.eye(3), atol=1e-15)
    vertices = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    points = _VERTEX_TO_GAUSS @ vertices           # barycentric (2/3, 1/6, 1/6) and permutations
    np.testing.assert_allclose(points, [[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]], atol=1e-15)
    # the rule (weights 1/3 of the area) integrates every quadratic exactly on the unit triangle
    for f, exact in ((lambda x, y: x * x, 1 / 12), (lambda x, y: x * y, 1 / 24), (lambda x, y: 1.0 + y, 2 / 3)):
        assert np.mean([f(*q) for q in points]) * 0.5 == pytest.approx(exact, rel=1e-14)


@pytest.mark.unit
@pytest.mark.parametrize("node_map", [None, "gauss"])
def test_the_stress_matrix_built_cell_by_cell_equals_dolfinx_assembly_of_its_form(node_map):
    """S = -int T(tau):D(v) dx from the reference integrals and each cell's Jacobian: its transpose and
    S (L (x) I_3) (S itself without L), against DOLFINx's assembly of the form on a mesh of distorted triangles of both
    orientations: equal to round-off."""
    import ufl
    from scipy import sparse
    from solver.alg.forms import _GAUSS_TO_VERTEX, StressMatrix, TransferMatrix, strain_rate, tensor_from_components
    from solver.mesh import simple as meshes
    mesh = meshes.rectangle(1.0, 0.5, 5, 3)[0]
    mesh.geometry.x[:, :2] += 0.03 * np.random.default_rng(3).uniform(-1.0, 1.0, (len(mesh.geometry.x), 2))
    cell = mesh.ufl_cell()
    W = fem.FunctionSpace(mesh, ufl.MixedElement([ufl.VectorElement("Lagrange", cell, 2),
                                                  ufl.FiniteElement("Lagrange", cell, 1)]))
    V, V2W = W.sub(0).collapse()
    Q = fem.VectorFunctionSpace(mesh, ("DG", 1), dim=3)
    L = None if node_map is None else _GAUSS_TO_VERTEX
    ST, mapped = StressMatrix(W, V, V2W, Q, L).matrices()
    v = ufl.TestFunctions(W)[0]
    reference = TransferMatrix(-ufl.inner(tensor_from_components(ufl.TrialFunction(Q)), strain_rate(v)) * ufl.dx)
    R = reference.assemble()
    scale = abs(R).max()
    assert abs(ST - R.T).max() <= 1e-14 * scale
    if L is not None:
        cells = Q.dofmap.list.array.reshape(-1, 3)
        n = len(cells) * 3
        rows = np.repeat(cells[:, :, None], 3, axis=2).ravel()
        cols = np.repeat(cells[:, None, :], 3, axis=1).ravel()
        local = sparse.csr_matrix((np.broadcast_to(L, (len(cells), 3, 3)).ravel(), (rows, cols)), shape=(n, n))
        R = R @ sparse.kron(local, sparse.identity(3))
    assert abs(mapped - R).max() <= 1e-14 * scale

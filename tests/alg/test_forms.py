"""The matrix form of the ALG right-hand side and of u -> D(u), against the UFL forms."""
import numpy as np
import pytest
from dolfinx import fem

from solver.alg.forms import strain_rate_components
from solver.collapse.scenario import Scenario
from solver.collapse.simulation import CollapseSimulation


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

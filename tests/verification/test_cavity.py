"""The Bingham lid-driven cavity (solver/verification/cavity.py): the ALG against the project's regularised reference.

Profiles are the vertical centreline u_x(0.5, y) at 201 points (m/s, lid speed U = 1 m/s).  Measured
(docs/validation.md, "The Bingham lid-driven cavity"): at Bi = 0 both solvers solve the same
discrete Stokes problem and agree to 1e-14 m/s on the same mesh; at Bi = 2 the ALG on 16 x 16 differs
from the regularised solve on 32 x 32 (epsilon = 1e-4 U/L) by at most 5.2e-4 m/s, and at Bi = 0 by
2.5e-4 m/s (the 16 x 16 discretisation error).
"""
import numpy as np
import pytest

from solver.verification import cavity

pytestmark = pytest.mark.verification

#: Coarse mesh of the ALG and fine mesh of the reference (cells per side).
COARSE, FINE = 16, 32


@pytest.fixture(scope="module")
def references():
    """The regularised reference profiles on the fine mesh, Bi = 0 and 2 (about 25 s)."""
    return {bingham: cavity.regularised_profile(bingham, FINE) for bingham in (0.0, 2.0)}


@pytest.mark.parametrize("bingham", [0.0, 2.0])
def test_the_alg_profile_on_16x16_is_the_regularised_profile_on_32x32_within_1e3(references, bingham):
    """|u_x^ALG(16 x 16) - u_x^reg(32 x 32)| <= 1e-3 m/s = 1e-3 U along the centreline, and the same for min u_x.

    Measured: 2.5e-4 (Bi = 0) and 5.2e-4 (Bi = 2) m/s (min u_x: 2.9e-5 and 4.8e-4).  The bound is twice
    the larger: the discretisation error of the coarse mesh (at Bi = 0 the regularised solve is the same
    Stokes problem, so nothing else is compared), with room for the stopping rules.  It resolves what
    the test is for: the profiles at Bi = 0 and 2 differ by up to 0.14 m/s (near the lid), and moving
    the lid's corner nodes changes min u_x on 16 x 16 by 7 % (issue 18), 15e-3 m/s.
    """
    y_ref, u_ref, _ = references[bingham]
    y, u, result = cavity.alg_profile(bingham, COARSE)
    assert result.converged
    np.testing.assert_array_equal(y, y_ref)
    assert np.abs(u - u_ref).max() <= 1e-3
    assert abs(u.min() - u_ref.min()) <= 1e-3
    assert abs(u[-1] - cavity.LID_SPEED) < 1e-14 and abs(u[0]) < 1e-14


def test_at_bi_0_the_two_solvers_give_the_same_discrete_stokes_flow():
    """Bingham number 0: the regularised Newton solve and the ALG are the same P2-P1 Stokes problem (16 x 16).

    Measured: 8e-15 m/s on 16 x 16, 6e-15 on 32 x 32, 3e-13 on 64 x 64.  This checks that both set the
    cavity up alike (corners fixed, lid speed, no body force); 1e-9 m/s leaves room for the tolerances
    of the two iterations.
    """
    _, u_ref, _ = cavity.regularised_profile(0.0, COARSE)
    _, u, _ = cavity.alg_profile(0.0, COARSE)
    assert np.abs(u - u_ref).max() <= 1e-9


def test_the_corners_are_fixed_and_the_lid_moves_between_them():
    """The lid is listed before the walls (cavity_conditions), so the walls hold the two top corners."""
    problem = cavity.alg_problem(0.0, 4)
    problem.solve()
    xy = problem.V.tabulate_dof_coordinates()[:, :2]
    u = problem.u.x.array.reshape(-1, 2)
    top = np.isclose(xy[:, 1], 1.0)
    corners = top & (np.isclose(xy[:, 0], 0.0) | np.isclose(xy[:, 0], 1.0))
    np.testing.assert_array_equal(u[corners], 0.0)
    np.testing.assert_array_equal(u[top & ~corners], [[cavity.LID_SPEED, 0.0]] * int((top & ~corners).sum()))


def test_the_bingham_number_sets_the_yield_stress():
    assert cavity.yield_stress(5.0) == 5.0 * cavity.VISCOSITY * cavity.LID_SPEED / cavity.SIDE

r"""The Bingham lid-driven cavity: a verification case of the ALG without gravity (issue 18).

The unit square ``[0, L]^2`` (L = 1 m) of a Bingham fluid (viscosity
``eta`` = 1 Pa s, yield stress ``kappa0``), steady, no inertia, no body
force; the lid ``y = L`` moves at ``U`` = 1 m/s, the other walls are fixed:

.. math::

    -\mathrm{div}\,\sigma' + \nabla p = 0, \quad \mathrm{div}\,u = 0, \qquad
    \sigma' = 2\eta D + \kappa_0 \frac{D}{\|D\|} \text{ where } D \ne 0, \quad
    \|\sigma'\| \le \kappa_0 \text{ where } D = 0,

with ``||A|| = sqrt(A:A/2)`` (the paper's norm) and the Bingham number

.. math::

    \mathrm{Bi} = \frac{\kappa_0 L}{\eta U}, \qquad \mathrm{Bi} \in \{0, 2, 5, 20\}.

Corners: the two top corners, shared by the lid and a side wall, are
**fixed** (u = 0).  :class:`~solver.alg.problem.ViscoplasticProblem` gives a
node shared by two Dirichlet parts to the part listed last, so
:func:`cavity_conditions` lists the lid first and the walls after it.

Output: the vertical centreline profile ``u_x(L/2, y)`` (m/s), sampled with
:func:`solver.mesh.sampling.sample_line`, from two solves on the same
P2-P1 spaces:

- :func:`alg_profile`: the ALG (``law="bingham"``, the yield stress exact);
- :func:`regularised_profile`: the project's own reference, a Bercovier–Engelman
  regularised solve by Newton's method (:mod:`solver.verification.regularised`),
  with the same fixed corners, on a finer mesh.

The test (tests/verification/test_cavity.py) and docs/validation.md (The Bingham
lid-driven cavity) give the measured numbers.
"""
from __future__ import annotations

import numpy as np

from solver.alg.problem import ViscoplasticProblem
from solver.alg.settings import AlgorithmSettings
from solver.errors import require, require_non_negative
from solver.mesh import simple as meshes
from solver.mesh.sampling import sample_line
from solver.physics.boundary import NoSlip, Velocity
from solver.physics.rheology import Rheology
from solver.verification.regularised import regularised_bingham_stokes

SIDE = 1.0          #: L, m
LID_SPEED = 1.0     #: U, m/s
VISCOSITY = 1.0     #: eta, Pa s
#: The Bingham numbers of the verification case.
BINGHAM_NUMBERS = (0.0, 2.0, 5.0, 20.0)
#: The ALG's settings of the case: r = 10 eta (converges at every Bi above), the relative increments of the
#: iterates below 1e-5 (the default stopping rule; on the residuals at 1e-5: 18 917 iterations, -0.20998).
ALG_SETTINGS = AlgorithmSettings(r=10.0 * VISCOSITY, increment_tol=1e-5, max_iterations=20000)
#: Regularisation of the reference, in units of U/L: below it the profile changes by < 1e-4 m/s (docs/validation.md).
REFERENCE_EPSILON = 1e-4
#: Newton's residual bound of the reference, in units of the stress scale times L, (eta U/L + kappa0) L (N/m).
REFERENCE_RESIDUAL = 1e-9


def yield_stress(bingham):
    """``kappa0 = Bi eta U / L`` in Pa."""
    require_non_negative("bingham", bingham)
    return bingham * VISCOSITY * LID_SPEED / SIDE


def cavity_conditions():
    """``{tag: condition}`` of :func:`solver.mesh.simple.rectangle`: the lid first, so the walls hold the corners."""
    return {meshes.TOP: Velocity((LID_SPEED, 0.0)),
            meshes.LEFT: NoSlip(), meshes.RIGHT: NoSlip(), meshes.BOTTOM: NoSlip()}


def alg_problem(bingham, cells, settings=ALG_SETTINGS):
    """The ALG problem of the cavity on ``cells x cells`` crossed cells (not yet solved)."""
    mesh, tags = meshes.rectangle(SIDE, SIDE, cells, cells)
    return ViscoplasticProblem(mesh, tags, Rheology(law="bingham", eta=VISCOSITY, kappa0=yield_stress(bingham)),
                               cavity_conditions(), density=1.0, gravity=(0.0, 0.0), settings=settings)


def centreline_profile(velocity, points=201):
    """``(y, u_x)``: the vertical centreline ``x = L/2`` from the bottom to the lid, ``points`` samples (m, m/s)."""
    xy, values = sample_line(velocity, (0.5 * SIDE, 0.0), (0.5 * SIDE, SIDE), points)
    return xy[:, 1], values[:, 0]


def alg_profile(bingham, cells, points=201, settings=ALG_SETTINGS):
    """``(y, u_x, result)`` of the ALG on ``cells x cells``; ``result`` the :class:`SolveResult`."""
    problem = alg_problem(bingham, cells, settings)
    result = problem.solve()
    y, u_x = centreline_profile(problem.u, points)
    problem.destroy()
    return y, u_x, result


def regularised_profile(bingham, cells, points=201, epsilon=REFERENCE_EPSILON):
    """``(y, u_x, newton_iterations)`` of the regularised reference on ``cells x cells``, ``epsilon`` in U/L."""
    require(isinstance(cells, int) and cells >= 1, "cells", cells, "must be an integer >= 1")
    mesh, _ = meshes.rectangle(SIDE, SIDE, cells, cells)
    on = np.isclose
    inside_lid = lambda x: on(x[1], SIDE) & (x[0] > 1e-12 * SIDE) & (x[0] < SIDE * (1 - 1e-12))  # noqa: E731
    walls = lambda x: on(x[0], 0.0) | on(x[0], SIDE) | on(x[1], 0.0)  # noqa: E731  (with the top corners)
    u, _, iterations = regularised_bingham_stokes(
        mesh, [(inside_lid, (LID_SPEED, 0.0)), (walls, (0.0, 0.0))], VISCOSITY, yield_stress(bingham),
        epsilon * LID_SPEED / SIDE, LID_SPEED / SIDE,
        REFERENCE_RESIDUAL * (VISCOSITY * LID_SPEED / SIDE + yield_stress(bingham)) * SIDE)
    y, u_x = centreline_profile(u, points)
    return y, u_x, iterations

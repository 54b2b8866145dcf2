r"""The rates of work of a step of the ALG problem, with its own velocity as the test function.

Testing the backward-Euler momentum equation (26) of a step with its solution ``u = u^k`` (``v = u``;
``div u = 0`` against the P1 pressures, so the pressure does no work) gives, per metre of width,

.. math::

    \frac{E_k^k - E_k^{k-1}}{\Delta t} + \frac{\rho}{2\Delta t}\int |u^k - u^{k-1}|^2
    + \int 2\eta\, D{:}D + \int (\sigma' - 2\eta D){:}D + \sum_{\text{Coulomb parts}} -\int_\Gamma \sigma_T u_T
    = \int \rho f \cdot u + (\text{the work of the unbalanced forces}),

``E_k = int rho |u|^2 / 2``; for the flowing law (7) ``sigma' = 2 eta D + kappa D / ||D||`` the plastic
part is ``(sigma' - 2 eta D):D = 2 kappa ||D||`` (``||A||^2 = A:A/2``).  Dirichlet parts and frictionless
slip do no work (the velocity is prescribed, or tangential with a normal traction); a prescribed nonzero
velocity or a traction part would, and is not counted here.  The internal terms are integrated with the
rule of the local step (the points of each cell, weight A/3: exact for the degree-2 products of
``multiplier_points: gauss``), the friction with the Coulomb parts' lumped boundary mass.
"""
from __future__ import annotations

from typing import Dict, NamedTuple

import ufl
from dolfinx import fem
from petsc4py import PETSc

from solver.physics.constitutive import tensor_norm


class Powers(NamedTuple):
    """The rates of a step (W per metre of width): ``gravity`` (int rho f.u), ``viscous`` and ``plastic``
    dissipation, ``friction`` by Coulomb part tag, and ``time_discretisation`` (backward Euler's).
    ``gravity`` is the work of the whole body force, rho f and the extra ``body_force``."""
    gravity: float
    viscous: float
    plastic: float
    friction: Dict[int, float]
    time_discretisation: float


def double_contraction(A, B):
    """``A:B`` of symmetric tensors stored as ``(A_xx, A_yy, A_xy)`` (..., 3)."""
    return A[..., 0] * B[..., 0] + A[..., 1] * B[..., 1] + 2.0 * A[..., 2] * B[..., 2]


class StepPowers:
    """The :class:`Powers` of the step just solved on a problem
    (:class:`~solver.alg.problem.ViscoplasticProblem`: its density, gravity and extra body force; the
    forms made once, here).  Call :meth:`rates` after the solve and before the step is accepted
    (``u_old`` still the last step's).
    """

    def __init__(self, problem):
        self.problem = problem
        mesh = problem.V.mesh
        rho = fem.Constant(mesh, PETSc.ScalarType(problem.density))
        u, u_old = problem.u, problem.u_old
        force = rho * fem.Constant(mesh, PETSc.ScalarType(tuple(problem.gravity)))
        if problem.body_force is not None:
            force = force + problem.body_force
        self._gravity = fem.form(ufl.dot(force, u) * ufl.dx)
        self._change = fem.form(0.5 * rho * ufl.inner(u - u_old, u - u_old) * ufl.dx)

    def rates(self, dt) -> Powers:
        """The step's :class:`Powers` at its time step ``dt`` (s; ``None`` for a steady problem: no
        time discretisation)."""
        p = self.problem
        D, sigma, pressure = p.point_state()
        eta = p.rheology.local_law(tensor_norm(D), pressure)[0]      # the viscosity at D, as the output's
        weights = p.dg1.weights
        internal = float(weights @ double_contraction(sigma, D))
        viscous = float(weights @ (2.0 * eta * double_contraction(D, D)))
        u = p.u.x.array
        friction = {part.tag: -float(part.lumped_mass @ (part.sigma_T * u[part.tangent_v_dofs]))
                    for part in p.coulomb_parts}
        return Powers(gravity=float(fem.assemble_scalar(self._gravity)), viscous=viscous, plastic=internal - viscous,
                      friction=friction,
                      time_discretisation=0.0 if dt is None else float(fem.assemble_scalar(self._change)) / dt)

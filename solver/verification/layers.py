"""Uniform layers on an incline: the verification problems with exact solutions (see exact.py).

The side boundaries of a finite strip carry the exact traction of a
uniform layer, ``sigma n = +-(p, -tau)`` with the lithostatic pressure
``p = rho g cos(theta)(H - y)`` and the shear stress
``tau = rho g sin(theta)(H - y)``, so the uniform layer solves the strip
problem; the bed ``y = 0`` adheres and the surface ``y = H`` is stress free.
"""
from __future__ import annotations

import numpy as np
import ufl

from solver.mesh import simple as meshes
from solver.physics.boundary import NoSlip, Traction
from solver.physics.parameters import TABLE1, gravity_vector
from solver.alg.problem import ViscoplasticProblem


def uniform_layer_problem(rheology, theta_deg, H, nx, ny, settings=None, length=0.02,
                          rho=TABLE1["rho"], g=TABLE1["g"]):
    """Steady problem of a layer of thickness ``H`` (m) on a bed inclined at ``theta_deg``.

    The strip ``[0, length] x [0, H]`` has ``nx x ny`` crossed cells.
    Returns a :class:`~solver.alg.problem.ViscoplasticProblem`.
    """
    msh, tags = meshes.rectangle(length, H, nx, ny)
    theta = np.deg2rad(theta_deg)
    X = ufl.SpatialCoordinate(msh)
    p = rho * g * np.cos(theta) * (H - X[1])
    tau = rho * g * np.sin(theta) * (H - X[1])
    conditions = {meshes.LEFT: Traction(ufl.as_vector([p, -tau])),
                  meshes.RIGHT: Traction(ufl.as_vector([-p, tau])),
                  meshes.BOTTOM: NoSlip()}
    return ViscoplasticProblem(msh, tags, rheology, conditions, density=rho,
                               gravity=gravity_vector(theta_deg, g), settings=settings)

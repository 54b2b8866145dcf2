"""Exact solutions for verification, each written once for numpy and UFL.

Every function takes the coordinates and an ``ops`` namespace,
:data:`NUMPY` or :data:`UFL`, that supplies ``sin``, ``cos``, ``sqrt``,
``max`` and ``min``; the same formula then gives nodal values (numpy) and
symbolic expressions for source terms and tractions (UFL, from
``ufl.SpatialCoordinate``).  Layers are on a bed inclined at ``theta``
(radians) in slope-aligned coordinates, y normal to the bed, free surface at
``y = H``, no slip at ``y = 0``.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import ufl

NUMPY = SimpleNamespace(sin=np.sin, cos=np.cos, sqrt=np.sqrt, max=np.maximum, min=np.minimum, pi=np.pi)
UFL = SimpleNamespace(sin=ufl.sin, cos=ufl.cos, sqrt=ufl.sqrt, max=ufl.max_value, min=ufl.min_value,
                      pi=np.pi)


def layer_pressure(y, H, theta, rho, g, ops=NUMPY):
    """Lithostatic pressure ``p = rho g cos(theta) (H - y)`` (Pa) of a uniform layer."""
    return rho * g * np.cos(theta) * (H - y)


def drucker_prager_layer(y, H, theta, rho, g, eta, mu_s, ops=NUMPY):
    """Velocity u_x (m/s) of a uniform Drucker–Prager layer with constant viscosity, eq. (18).

    ``u = rho g (sin theta - mu_s cos theta)(H y - y^2/2) / eta``; the whole
    layer flows when ``tan theta > mu_s``.
    """
    return rho * g * (np.sin(theta) - mu_s * np.cos(theta)) * (H * y - 0.5 * y * y) / eta


def bagnold_inertial_number(theta, mu_s, mu_2, I0):
    """``I_theta = I0 (tan theta - mu_s)/(mu_2 - tan theta)``: mu(I_theta) = tan theta, eq. (11)."""
    return I0 * (np.tan(theta) - mu_s) / (mu_2 - np.tan(theta))


def bagnold_layer(y, H, theta, rho, g, mu_s, mu_2, I0, k, ops=NUMPY):
    """Velocity u_x (m/s) of a uniform mu(I) layer (Bagnold profile), eqs. (10)-(12).

    ``u = (2/3)(I_theta/k) sqrt(rho g cos theta) [H^{3/2} - (H - y)^{3/2}]``.
    """
    I_theta = bagnold_inertial_number(theta, mu_s, mu_2, I0)
    depth = ops.max(H - y, 0.0)
    return (2.0 / 3.0) * (I_theta / k) * np.sqrt(rho * g * np.cos(theta)) * (H ** 1.5 - depth * ops.sqrt(depth))


def bingham_plug_height(H, theta, rho, g, kappa0):
    """Height ``y_p = H - kappa0/(rho g sin theta)`` (m) above which a Bingham layer is rigid."""
    return H - kappa0 / (rho * g * np.sin(theta))


def bingham_layer(y, H, theta, rho, g, eta, kappa0, ops=NUMPY):
    """Velocity u_x (m/s) of a uniform Bingham layer (mu_s = 0, cohesion kappa0 > 0).

    Sheared below ``y_p`` (:func:`bingham_plug_height`),
    ``u = rho g sin(theta) (y_p y - y^2/2)/eta``, and a rigid plug above it.
    """
    y_p = bingham_plug_height(H, theta, rho, g, kappa0)
    y_s = ops.min(y, y_p)
    return rho * g * np.sin(theta) * (y_p * y_s - 0.5 * y_s * y_s) / eta


def manufactured_velocity(x, y, ops=NUMPY):
    """Divergence-free velocity (m/s) on the unit square, from the stream function
    ``psi = sin^2(pi x) sin^2(pi y) / pi``: ``u = (d psi/dy, -d psi/dx)``."""
    pi = ops.pi
    return (ops.sin(pi * x) ** 2 * ops.sin(2 * pi * y),
            -ops.sin(2 * pi * x) * ops.sin(pi * y) ** 2)


def manufactured_pressure(x, y, ops=NUMPY):
    """Pressure (Pa) of the manufactured Newtonian solution."""
    return ops.cos(ops.pi * x) * ops.cos(ops.pi * y)


def manufactured_stokes_data(mesh, eta):
    """UFL body force ``f = -div(2 eta D(u)) + grad p`` (N/m^3) and stress ``2 eta D(u) - p I``
    of the manufactured solution (Newtonian, kappa = 0, steady)."""
    X = ufl.SpatialCoordinate(mesh)
    u = ufl.as_vector(manufactured_velocity(X[0], X[1], UFL))
    p = manufactured_pressure(X[0], X[1], UFL)
    stress = 2 * eta * ufl.sym(ufl.grad(u)) - p * ufl.Identity(2)
    return -ufl.div(stress), stress

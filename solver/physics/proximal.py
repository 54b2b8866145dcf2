r"""The proximal maps of the dissipations and their derivatives: the pointwise kernels of the Newton step solver.

The flowing law (7) is the subdifferential of a convex dissipation
``psi(gamma)`` of the strain rate: ``sigma' in d psi(gamma)`` with

.. math::

    d\psi(\gamma) = 2\eta(|\gamma|, p)\,\gamma + \kappa(p)\,\frac{\gamma}{|\gamma|}
    \quad (\gamma \ne 0), \qquad
    d\psi(0) = \{\sigma' : |\sigma'| \le \kappa(p)\},

and the regularised friction (25) the subdifferential of ``psi_f(delta) =
eta_f delta^2 / 2 + tau |delta|`` of the slip rate, ``tau = mu_C [-sigma_n]_+``.
Given a trial stress ``T`` and a parameter ``r > 0`` (Pa s), the proximal
map solves

.. math::

    T - r\gamma \in d\psi(\gamma),

a unique ``gamma`` (``psi`` convex), and returns the stress ``sigma' = T - r gamma``.
It is the local step (33) of the ALG with the viscosity taken at the
solution's own strain rate ``|gamma|`` (the ALG takes it at ``||D(u)||`` of
step 1, lagged): the same law, so the same solutions.  The Newton step
solver (:mod:`solver.alg.newton`) needs the map's derivatives with respect to
``T`` and to the pressure (through ``kappa(p) = kappa0 + mu_s [p]_+`` and the
mu(I) viscosity of eq. 14), which are returned with it.

In-plane deviators are handled in the coordinates ``(a, b) = (A_xx, A_xy)``
(``A_yy = -A_xx``): with them ``||A|| = sqrt(A:A/2) = sqrt(a^2 + b^2)``, the
Euclidean norm, and ``A:B = 2 (a a' + b b')``.

Scalar equation of the norm ``g = |gamma|`` where ``|T| > kappa`` (plastic):

- constant ``eta`` (and Bingham): ``(2 eta + r) g = |T| - kappa``;
- mu(I), eq. (14), rate floor (the paper's): ``(2 max(eta_min, eta14(g, p)) + r) g = |T| - kappa``;
- mu(I), total floor (Lagrée et al. 2011): ``max(kappa + 2 eta14(g, p) g, 2 eta_min g) + r g = |T|``;

with ``eta14(g, p) = (mu_2 - mu_s) p / (2 g + (I0/k) sqrt(p))``.  Every
left-hand side is increasing in ``g`` (a maximum of increasing functions), so
the root is the smaller of the roots of the branches; the eq. (14) branch is
a quadratic, solved in closed form.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


def deviator_coordinates(A):
    """``(a, b) = (A_xx, A_xy)`` of in-plane deviators stored as ``(xx, yy, xy)``, shape (n, 3) -> (n, 2)."""
    A = np.asarray(A, dtype=float)
    return np.column_stack([A[:, 0], A[:, 2]])


def deviator_components(ab):
    """``(xx, yy, xy) = (a, -a, b)`` of deviators given by their coordinates, shape (n, 2) -> (n, 3)."""
    ab = np.asarray(ab, dtype=float)
    return np.column_stack([ab[:, 0], -ab[:, 0], ab[:, 1]])


class Proximal(NamedTuple):
    """The proximal map at ``n`` points (coordinates ``(a, b)``).

    ``stress``: sigma' = T - r gamma (Pa, (n, 2)); ``strain_rate``: gamma (1/s, (n, 2));
    ``tangent``: d sigma' / d T ((n, 2, 2), dimensionless); ``pressure_derivative``:
    d sigma' / d p ((n, 2), the yield limit's and the viscosity's dependence on p);
    ``plastic``: ``|T| > kappa`` (n,); ``norm``: ``|gamma|`` (1/s).
    """

    stress: np.ndarray
    strain_rate: np.ndarray
    tangent: np.ndarray
    pressure_derivative: np.ndarray
    plastic: np.ndarray
    norm: np.ndarray


def _mu_i_branch(s, p, r, c1, c2):
    """The eq. (14) branch ``(2 eta14(g, p) + r) g = s``: ``(g, dg/ds, dg/dp)`` (p > 0 where it matters)."""
    s = np.maximum(s, 0.0)
    root_p = np.sqrt(np.maximum(p, 0.0))
    B = 2.0 * c1 * np.maximum(p, 0.0) + r * c2 * root_p - 2.0 * s
    sqrt_disc = np.sqrt(B * B + 8.0 * r * s * c2 * root_p)
    # the positive root of 2 r g^2 + B g - s c2 sqrt(p) = 0, in the form without cancellation for B > 0
    g = np.where(B > 0, 2.0 * s * c2 * root_p / np.where(B + sqrt_disc > 0, B + sqrt_disc, 1.0),
                 (sqrt_disc - B) / (4.0 * r))
    F_g = np.where(sqrt_disc > 0, sqrt_disc, 1.0)              # 4 r g + B at the root
    F_s = -2.0 * g - c2 * root_p
    half_inverse_root = np.where(root_p > 0, 0.5 / np.where(root_p > 0, root_p, 1.0), 0.0)
    F_p = (2.0 * c1 + r * c2 * half_inverse_root) * g - s * c2 * half_inverse_root
    return g, -F_s / F_g, np.where(p > 0, -F_p / F_g, 0.0)


def dissipation_proximal(T, p, rheology, r):
    """The proximal map of the dissipation of eq. (7) at trial stresses ``T`` ((n, 2), Pa), pressures ``p``
    (n,), Pa) and parameters ``r`` ((n,), Pa s), for a :class:`~solver.physics.rheology.Rheology`; a
    :class:`Proximal` (module docstring)."""
    T = np.asarray(T, dtype=float)
    p = np.asarray(p, dtype=float)
    r = np.broadcast_to(np.asarray(r, dtype=float), p.shape)
    T_norm = np.hypot(T[:, 0], T[:, 1])
    kappa = rheology.yield_limit(p)
    dkappa = np.where(p > 0, rheology.mu_s, 0.0)
    zero = np.zeros_like(T_norm)
    if rheology.law in ("constant", "bingham"):
        g = np.maximum(T_norm - kappa, 0.0) / (2.0 * rheology.eta + r)
        g_T, g_kappa, g_p = 1.0 / (2.0 * rheology.eta + r), -1.0 / (2.0 * rheology.eta + r), zero
        plastic = T_norm > kappa
    else:
        c1, c2, eta_min = rheology.mu_2 - rheology.mu_s, rheology.I0 / rheology.k, rheology.eta_min
        if rheology.viscosity_floor == "total":
            # max(kappa + 2 eta14 g, 2 eta_min g) + r g = |T|; rigid only where |T| <= kappa
            floored, g_floored = 1.0 / (2.0 * eta_min + r), T_norm / (2.0 * eta_min + r)
            g14, g14_s, g14_p = _mu_i_branch(T_norm - kappa, p, r, c1, c2)
            use_floor = g_floored <= g14
            g = np.where(use_floor, g_floored, g14)
            g_T = np.where(use_floor, floored, g14_s)
            g_kappa = np.where(use_floor, 0.0, -g14_s)
            g_p = np.where(use_floor, 0.0, g14_p)
        else:
            floored = 1.0 / (2.0 * eta_min + r)
            g_floored = np.maximum(T_norm - kappa, 0.0) * floored
            g14, g14_s, g14_p = _mu_i_branch(T_norm - kappa, p, r, c1, c2)
            use_floor = g_floored <= g14
            g = np.where(use_floor, g_floored, g14)
            g_T = np.where(use_floor, floored, g14_s)
            g_kappa, g_p = -g_T, np.where(use_floor, 0.0, g14_p)
        plastic = T_norm > kappa
        g = np.where(plastic, g, 0.0)
    safe_norm = np.where(T_norm > 0, T_norm, 1.0)
    n = T / safe_norm[:, None]
    gamma = (np.where(plastic, g, 0.0))[:, None] * n
    stress = T - r[:, None] * gamma
    radial = 1.0 - r * g_T
    tangential = 1.0 - r * g / safe_norm
    nn = n[:, :, None] * n[:, None, :]
    identity = np.eye(2)[None]
    tangent = np.where(plastic[:, None, None],
                       radial[:, None, None] * nn + tangential[:, None, None] * (identity - nn), identity)
    dg_dp = g_kappa * dkappa + g_p
    pressure_derivative = np.where(plastic[:, None], -(r * dg_dp)[:, None] * n, 0.0)
    return Proximal(stress, gamma, tangent, pressure_derivative, plastic, np.where(plastic, g, 0.0))


class FrictionProximal(NamedTuple):
    """The proximal map of the regularised friction (25) at ``n`` nodes.

    ``stress``: sigma_T = S + r_f delta (Pa); ``slip_rate``: delta (m/s); ``shear_derivative``:
    d sigma_T / d S; ``normal_derivative``: d sigma_T / d sigma_n; ``slip``: ``|S| > tau``.
    """

    stress: np.ndarray
    slip_rate: np.ndarray
    shear_derivative: np.ndarray
    normal_derivative: np.ndarray
    slip: np.ndarray


def friction_proximal(S, sigma_n, mu, eta_f, r_f):
    """The local step (34) as a proximal map with its derivatives: ``S = sigma_T - r_f u_T`` (Pa), the normal
    stress ``sigma_n`` (Pa, negative in compression), mu_C, eta_f (Pa s/m), r_f (Pa s/m) per node.

    ``delta = -[1 - tau/|S|]_+ S / (eta_f + r_f)`` (:func:`~solver.physics.constitutive.slip_multiplier`),
    ``sigma_T = S + r_f delta``: where slipping ``sgn(S) (eta_f |S| + r_f tau) / (eta_f + r_f)``, else ``S``.
    """
    S = np.asarray(S, dtype=float)
    sigma_n = np.asarray(sigma_n, dtype=float)
    r_f = np.broadcast_to(np.asarray(r_f, dtype=float), S.shape)
    tau = mu * np.maximum(-sigma_n, 0.0)
    slip = np.abs(S) > tau
    sign = np.sign(S)
    stress = np.where(slip, sign * (eta_f * np.abs(S) + r_f * tau) / (eta_f + r_f), S)
    shear_derivative = np.where(slip, eta_f / (eta_f + r_f), 1.0)
    normal_derivative = np.where(slip & (sigma_n < 0), -mu * sign * r_f / (eta_f + r_f), 0.0)
    return FrictionProximal(stress, (stress - S) / r_f, shear_derivative, normal_derivative, slip)

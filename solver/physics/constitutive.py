"""Constitutive laws of Ionescu et al. (2015), one function per equation.

All functions act on numpy arrays, node by node (vectorised, no Python
loops): they are the pointwise kernels of the local steps of the augmented
Lagrangian iteration and of the derived output fields.

In-plane symmetric tensors are stored as arrays of shape ``(..., 3)`` with
components ``(A_xx, A_yy, A_xy)``; the out-of-plane components vanish
(Section 2.3).  The norm is the paper's ``||A|| = sqrt(A:A / 2)``
everywhere.

Units: stresses and pressure in Pa, strain rates in 1/s, viscosities in
Pa s, the friction viscosity eta_f in Pa s/m, velocities in m/s.
"""
from __future__ import annotations

import numpy as np


def positive_part(x):
    """``[x]_+ = max(0, x)`` (notation of Section 2.1)."""
    return np.maximum(x, 0.0)


def tensor_norm(A):
    """Second invariant ``||A|| = sqrt(A:A/2)`` of in-plane tensors ``A`` of shape (..., 3).

    ``A:A = A_xx^2 + A_yy^2 + 2 A_xy^2`` for the symmetric tensor stored as
    ``(A_xx, A_yy, A_xy)``.
    """
    return np.sqrt(tensor_norm_squared(A))


#: ``A:A / 2`` of ``(A_xx, A_yy, A_xy)`` as weights of the squared components (:func:`tensor_norm_squared`).
_HALF_DOUBLE_CONTRACTION = np.array([0.5, 0.5, 1.0])


def tensor_norm_squared(A):
    """``||A||^2 = A:A/2 = (A_xx^2 + A_yy^2 + 2 A_xy^2) / 2`` of tensors of shape (..., 3)."""
    A = np.asarray(A)
    return (A * A) @ _HALF_DOUBLE_CONTRACTION


def yield_limit(p, kappa0, mu_s):
    """Drucker–Prager yield limit, eq. (9): ``kappa(p) = kappa0 + mu_s [p]_+`` in Pa.

    The positive part keeps the yield limit non-negative where the discrete
    pressure is slightly negative (free surface, front): a material in
    tension has no frictional strength.
    """
    return kappa0 + mu_s * positive_part(p)


def constant_viscosity(strain_rate_norm, eta):
    """Constant viscosity ``eta`` (Pa s) of the Drucker–Prager fluid, eq. (18)."""
    return np.full_like(np.asarray(strain_rate_norm, dtype=float), float(eta))


def mu_i_viscosity(strain_rate_norm, p, mu_s, mu_2, I0, k, eta_min):
    """Viscosity of the mu(I) rheology, eq. (14), floored at ``eta_min``.

    ``eta = (mu_2 - mu_s) [p]_+ / (2 ||D|| + (I0/k) sqrt([p]_+))``, then
    ``max(eta, eta_min)`` (Section 2.4: eta_min = 0.1 Pa s in the paper).

    Where the pressure vanishes (free surface) the fraction is 0/0 when
    also ``||D|| = 0``; it is defined there by continuity in ``p`` as 0, so
    the result is ``eta_min``.  Never NaN or inf for finite inputs.

    Args:
        strain_rate_norm: ``||D||`` in 1/s.
        p: pressure in Pa.
        k: ``d sqrt(rho_s)`` in kg^1/2 m^-1/2.
        eta_min: floor in Pa s (> 0 for the augmented Lagrangian).
    """
    p_pos = positive_part(np.asarray(p, dtype=float))
    numerator = (mu_2 - mu_s) * p_pos
    denominator = 2.0 * np.asarray(strain_rate_norm, dtype=float) + (I0 / k) * np.sqrt(p_pos)
    safe = denominator > 0.0
    eta = np.divide(numerator, denominator, out=np.zeros_like(numerator), where=safe)
    return np.maximum(eta, eta_min)


def total_viscosity_floor(strain_rate_norm, eta, kappa, eta_min):
    """The law with the *total* effective viscosity floored at ``eta_min`` (Lagrée, Staron & Popinet 2011).

    The stress of the flowing law (7) has the norm ``kappa + 2 eta ||D||``
    (``mu(I) p`` for eq. 14 without a floor); Lagrée et al. floor the total
    viscosity ``(kappa + 2 eta ||D||) / (2 ||D||)`` at ``eta_min``, i.e. the
    stress norm is ``max(kappa + 2 eta ||D||, 2 eta_min ||D||)``.  Where the
    second is larger the material is Newtonian: returns ``(eta, kappa)``
    with ``(eta_min, 0)`` there and the arguments elsewhere.  At ``||D|| = 0``
    the yield limit holds (rigid) unless ``kappa = 0``.
    """
    D = np.asarray(strain_rate_norm, dtype=float)
    newtonian = np.asarray(kappa) + 2.0 * np.asarray(eta) * D <= 2.0 * eta_min * D
    return np.where(newtonian, eta_min, eta), np.where(newtonian, 0.0, kappa)


def inertial_number(strain_rate_norm, p, k):
    """Inertial number, eq. (10): ``I = 2 ||D|| d / sqrt(p/rho_s) = 2 ||D|| k / sqrt(p)``.

    ``I`` is undefined where ``p <= 0`` (the paper notes it at the free
    surface); there it is returned as ``+inf`` where ``||D|| > 0`` and 0
    where the material is at rest, so that ``mu(I)`` tends to ``mu_2`` and
    ``mu_s`` respectively.  No NaN is produced.
    """
    D = np.asarray(strain_rate_norm, dtype=float)
    p = np.asarray(p, dtype=float)
    pressurised = p > 0.0
    root = np.sqrt(np.where(pressurised, p, 1.0))
    with np.errstate(over="ignore"):    # a vanishing positive p gives I = inf, as at p = 0
        return np.where(pressurised, 2.0 * D * k / root, np.where(D > 0.0, np.inf, 0.0))


def friction_coefficient_mu_i(I, mu_s, mu_2, I0):
    """Friction coefficient of the mu(I) rheology, eq. (11).

    ``mu(I) = mu_s + (mu_2 - mu_s) / (1 + I0/I)``, written as
    ``mu_s + (mu_2 - mu_s) I / (I + I0)`` so that ``I = 0`` gives ``mu_s``
    and ``I = inf`` gives ``mu_2`` without a division by zero.
    """
    I = np.asarray(I, dtype=float)
    fraction = np.where(np.isinf(I), 1.0, I / (np.where(np.isinf(I), 1.0, I) + I0))
    return mu_s + (mu_2 - mu_s) * fraction


def stress_deviator(D, eta, kappa):
    """Flowing constitutive law, eq. (7): ``sigma' = 2 eta D + kappa D/||D||`` where ``D != 0``.

    Where ``D = 0`` the law only states ``||sigma'|| <= kappa``; this
    function returns 0 there (the minimum-norm admissible stress).
    ``D`` has shape (n, 3); ``eta`` and ``kappa`` shape (n,).
    """
    D = np.asarray(D, dtype=float)
    norm = tensor_norm(D)
    plastic = np.divide(kappa, norm, out=np.zeros_like(norm), where=norm > 0.0)
    return (2.0 * eta + plastic)[..., None] * D


def yield_function(sigma_dev, kappa):
    """Yield function ``F = ||sigma'|| - kappa(p)`` in Pa (Section 2.1): ``F <= 0`` at rest."""
    return tensor_norm(sigma_dev) - kappa


def strain_rate_multiplier(trial_stress, eta, kappa, r):
    """Local step (33): the strain-rate multiplier ``gamma`` from ``T = sigma' + r D(u)``.

    ``gamma = [1 - kappa/||T||]_+ T / (2 eta + r)``: the proximal map of
    the dissipation ``eta ||gamma||_F^2 + 2 kappa ||gamma||`` for the
    Frobenius inner product used in step 1.  Zero where ``||T|| <= kappa``
    (the rigid zone), which also covers ``T = 0``.

    Args:
        trial_stress: ``T`` of shape (n, 3) in Pa.
        eta, kappa: shape (n,), in Pa s and Pa.
        r: augmentation parameter in Pa s.
    """
    T = np.asarray(trial_stress, dtype=float)
    norm = tensor_norm(T)
    factor = np.divide(positive_part(norm - kappa), norm, out=np.zeros_like(norm), where=norm > 0.0)
    return (factor / (2.0 * eta + r))[..., None] * T


def slip_multiplier(trial_shear, normal_stress, mu, eta_f, r_f):
    """Local step (34): the slip-rate multiplier ``delta`` on a Coulomb boundary.

    With ``S = sigma_T - r_f u_T`` (tangential components, Pa),
    ``delta = -[1 - mu_C [-sigma_n]_+ / |S|]_+ S / (eta_f + r_f)`` in m/s:
    the proximal map of the regularised friction (25).  Zero while
    ``|S| <= mu_C [-sigma_n]_+`` (stick).

    Args:
        trial_shear: ``S``, shape (n,) (the tangential direction is one
            vector per node in 2-D, so the tangential fields are scalars).
        normal_stress: ``sigma_n`` in Pa, negative in compression.
        mu: Coulomb coefficient mu_C (dimensionless; ``CoulombFriction.mu``).
        eta_f: friction regularisation viscosity in Pa s/m.
        r_f: friction augmentation parameter in Pa s/m.
    """
    S = np.asarray(trial_shear, dtype=float)
    magnitude = np.abs(S)
    threshold = mu * positive_part(-np.asarray(normal_stress, dtype=float))
    factor = np.divide(positive_part(magnitude - threshold), magnitude,
                       out=np.zeros_like(magnitude), where=magnitude > 0.0)
    return -factor * S / (eta_f + r_f)

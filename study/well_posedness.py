"""Linear well-posedness (Hadamard stability) of the rheologies of Ionescu et al. (2015), issue 32 step 2.

The derivation is in ``docs/well_posedness.md``; this module evaluates it.  Pure numpy; SI units.

Conventions (the code's, :mod:`solver.physics.constitutive`): ``||A|| = sqrt(A:A/2)``.  Every law is
``sigma' = tau(gamma_dot, p) D/||D||`` with ``tau = ||sigma'||`` (the shear stress of a simple shear) and
``gamma_dot = 2 ||D||`` (its shear rate), so that ``I = gamma_dot k / sqrt(p)`` (eq. 10, ``k = d sqrt(rho_s)``):

* ``coulomb``: ``tau = kappa0 + mu_s p`` (rate independent);
* ``constant`` (the Drucker–Prager fluid, eq. 18): ``tau = kappa0 + mu_s p + eta gamma_dot``, i.e.
  ``||sigma'|| = kappa + 2 eta ||D||``;
* ``mu_i`` (eq. 14 with the floor eta_min): ``viscosity_floor: rate`` (the paper's, the code's default):
  ``tau = kappa0 + mu_s p + max((mu(I) - mu_s) p, eta_min gamma_dot)``; ``total``:
  ``tau = max(kappa0 + mu(I) p, eta_min gamma_dot)``; ``mu(I) = mu_s + (mu_2 - mu_s) I/(I + I0)`` (eq. 11).

The positive part ``[p]_+`` of the code is kept: where ``p <= 0`` the yield limit is ``kappa0``, mu(I) has no
``p`` to act on and the floor holds, and ``d tau/d p = 0``.

Sensitivities: ``mu = tau/p``, ``alpha = d ln tau / d ln gamma_dot``, ``pi = d ln tau / d ln p``,
``beta = d tau / d p = mu pi``, and the secant viscosity ``eta_s = tau/gamma_dot`` (Pa s).

Results (plane wave ``exp(i k e.x)``, ``e`` at angle ``phi`` to the principal axis of stretching,
``b = cos 2 phi``; frozen coefficients; ``rho`` the bulk density of eq. 15):

* ``rho dlnA/dt = -k^2 Q(b) + O(rho gamma_dot)`` with
  ``Q(b) = eta_s [(1 - alpha) b^2 - beta b + alpha] / (1 - beta b)``;
* ``min_b Q = eta_s min(1, (2 alpha - 1 + s)/(1 + s))``, ``s = sqrt(1 - beta^2)``;
* well-posed iff ``|beta| < 1`` and ``2 alpha - 1 + s > 0``, i.e. iff ``|beta| < 1`` and
  (``H = 4 alpha^2 - 4 alpha + beta^2 < 0`` or ``alpha >= 1/2``).  For ``tau = mu(I) p``: ``alpha = I mu'/mu``,
  ``beta = mu (1 - I mu'/(2 mu))``, and ``H < 0`` is the condition of Barker, Schaeffer, Bohorquez & Gray
  (J. Fluid Mech. 779, 2015), restated as eq. (3.9) of Barker & Gray (J. Fluid Mech. 828, 2017).

The O(1) terms are those of a Kelvin mode of the uniform simple shear ``u = (gamma_dot y, 0)`` at uniform
``p`` (:func:`shear_rate_term`), exact for that base state.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from solver.mesh import geometry
from solver.physics.parameters import TABLE1
from solver.physics.rheology import RheologyParameters

#: The laws: Coulomb (a reference), the Drucker–Prager fluid (eq. 18) and mu(I) with its floor (eq. 14).
LAWS = ("coulomb", "constant", "mu_i")
#: What eta_min floors (law ``mu_i``), as ``solver.physics.rheology.VISCOSITY_FLOORS``.
FLOORS = ("rate", "total")
#: Angles of the wave vector to the flow direction x of the simple shear, radians (the growth is pi-periodic).
ANGLES = np.linspace(0.0, np.pi, 720, endpoint=False)
#: Default strain-rate norm ||D|| (1/s) above which a cell is flowing (docs/well_posedness.md, "threshold").
FLOWING = 0.1


#: The defaults of the code's rheology (:class:`solver.physics.rheology.RheologyParameters`, their one owner).
_CODE = {f.name: f.default for f in fields(RheologyParameters)}


@dataclass(frozen=True)
class Law:
    """A rheology in the code's conventions (the parameters of :class:`solver.physics.rheology.RheologyParameters`,
    with its defaults, and the rate-independent ``coulomb`` law it has not); ``rho`` is the bulk density (kg/m^3)."""

    law: str = _CODE["law"]
    mu_s: float = _CODE["mu_s"]
    mu_2: float = _CODE["mu_2"]
    I0: float = _CODE["I0"]
    k: float = _CODE["k"]
    eta: float = _CODE["eta"]
    eta_min: float = _CODE["eta_min"]
    viscosity_floor: str = _CODE["viscosity_floor"]
    kappa0: float = _CODE["kappa0"]
    rho: float = TABLE1["rho"]

    def __post_init__(self):
        if self.law not in LAWS or self.viscosity_floor not in FLOORS:
            raise ValueError(f"law {self.law!r} must be one of {LAWS}, floor {self.viscosity_floor!r} of {FLOORS}")

    @classmethod
    def of(cls, rheology, rho=TABLE1["rho"]):
        """The law of a :class:`solver.physics.rheology.RheologyParameters` (``bingham``: ``constant``, mu_s 0)."""
        law = "constant" if rheology.law in ("constant", "bingham") else "mu_i"
        return cls(law=law, mu_s=rheology.mu_s, mu_2=rheology.mu_2, I0=rheology.I0, k=rheology.k,
                   eta=rheology.eta, eta_min=rheology.eta_min, viscosity_floor=rheology.viscosity_floor,
                   kappa0=rheology.kappa0, rho=rho)


def gamma_dot_of(strain_rate_norm):
    """The shear rate ``gamma_dot = 2 ||D||`` (1/s) of the code's norm ``||D|| = sqrt(D:D/2)``."""
    return 2.0 * np.asarray(strain_rate_norm, dtype=float)


def inertial_number(gamma_dot, p, k=TABLE1["k"]):
    """``I = gamma_dot k / sqrt(p)`` (eq. 10 with ``gamma_dot = 2 ||D||``); inf where ``p <= 0``."""
    g, p = np.broadcast_arrays(np.asarray(gamma_dot, dtype=float), np.asarray(p, dtype=float))
    root = np.sqrt(np.where(p > 0.0, p, 1.0))
    return np.where(p > 0.0, g * k / root, np.inf)


def sensitivities(law, gamma_dot, p):
    """``dict(tau, mu, alpha, pi, beta, eta_s, floored)`` of ``law`` at shear rate ``gamma_dot`` > 0 and pressure p.

    ``tau`` (Pa), ``mu = tau/p`` (inf where p <= 0), ``alpha = dln tau/dln gamma_dot``,
    ``pi = dln tau/dln p`` (0 where p <= 0), ``beta = dtau/dp``, ``eta_s = tau/gamma_dot`` (Pa s), ``floored``:
    where the mu(I) law is on its floor branch.  One-sided derivatives at the kink of the floor (the branch
    that holds at the state).  NaN where ``gamma_dot <= 0`` (rigid: no linearisation).
    """
    g, p = np.broadcast_arrays(np.asarray(gamma_dot, dtype=float), np.asarray(p, dtype=float))
    pp = np.maximum(p, 0.0)
    pressurised = p > 0.0
    mu_s = np.where(pressurised, law.mu_s, 0.0)
    floored = np.zeros(g.shape, dtype=bool)
    if law.law == "coulomb":
        tau = law.kappa0 + law.mu_s * pp
        dtau_dg = np.zeros_like(tau)
        beta = mu_s.copy()
    elif law.law == "constant":
        tau = law.kappa0 + law.mu_s * pp + law.eta * g
        dtau_dg = np.full_like(tau, law.eta)
        beta = mu_s.copy()
    else:
        I = inertial_number(g, p, law.k)
        finite = np.isfinite(I)
        Ifin = np.where(finite, I, 0.0)
        spread = law.mu_2 - law.mu_s
        mu_i = law.mu_s + spread * np.where(finite, Ifin / (Ifin + law.I0), 1.0)
        dmu = np.where(finite, spread * law.I0 / (Ifin + law.I0) ** 2, 0.0)      # mu'(I)
        tau = law.kappa0 + mu_i * pp
        dtau_dg = pp * dmu * Ifin / np.where(g > 0.0, g, 1.0)                    # p mu'(I) I / gamma_dot
        beta = np.where(pressurised, mu_i - 0.5 * dmu * Ifin, 0.0)              # mu - I mu'/2
        if law.viscosity_floor == "rate":
            floored = (mu_i - law.mu_s) * pp <= law.eta_min * g
            tau = np.where(floored, law.kappa0 + law.mu_s * pp + law.eta_min * g, tau)
            dtau_dg = np.where(floored, law.eta_min, dtau_dg)
            beta = np.where(floored, mu_s, beta)
        else:
            floored = law.kappa0 + mu_i * pp <= law.eta_min * g
            tau = np.where(floored, law.eta_min * g, tau)
            dtau_dg = np.where(floored, law.eta_min, dtau_dg)
            beta = np.where(floored, 0.0, beta)
    moving = g > 0.0
    gs = np.where(moving, g, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = np.where(moving & (tau > 0.0), dtau_dg * gs / tau, np.nan)
        mu = np.where(pressurised, tau / np.where(pressurised, p, 1.0), np.inf)
        pi = np.where(pressurised, beta * np.where(pressurised, p, 1.0) / tau, 0.0)
    return dict(tau=tau, mu=mu, alpha=alpha, pi=pi, beta=beta, eta_s=tau / gs, floored=floored & moving)


def effective_friction(law, gamma_dot, p):
    """``mu_eff = tau/p`` of ``law`` at ``(gamma_dot, p)`` (inf where p <= 0)."""
    return sensitivities(law, gamma_dot, p)["mu"]


def hadamard_discriminant(mu, rate_sensitivity, pressure_sensitivity):
    """``H = 4 alpha^2 - 4 alpha + (mu pi)^2`` with ``alpha = dln tau/dln gamma_dot``, ``pi = dln tau/dln p``.

    ``mu pi = dtau/dp = beta``.  For ``tau = mu(I) p`` (``alpha = I mu'/mu``, ``pi = 1 - I mu'/(2 mu)``) this is
    Barker et al.'s (2015) ``4 (I mu'/mu)^2 - 4 I mu'/mu + mu^2 (1 - I mu'/(2 mu))^2``: ``H < 0`` is well-posed.
    It decides alone where ``alpha < 1/2``; see :func:`is_well_posed`.
    """
    a = np.asarray(rate_sensitivity, dtype=float)
    beta = np.asarray(mu, dtype=float) * np.asarray(pressure_sensitivity, dtype=float)
    return 4.0 * a * a - 4.0 * a + beta * beta


def well_posed(alpha, beta):
    """True where ``Q(b) > 0`` for every direction: ``|beta| < 1`` and ``2 alpha - 1 + sqrt(1 - beta^2) > 0``."""
    alpha, beta = np.asarray(alpha, dtype=float), np.asarray(beta, dtype=float)
    s = np.sqrt(np.clip(1.0 - beta * beta, 0.0, None))
    return (np.abs(beta) < 1.0) & (2.0 * alpha - 1.0 + s > 0.0)


def is_well_posed(mu, rate_sensitivity, pressure_sensitivity):
    """:func:`well_posed` from ``(mu, alpha, pi)``: ``H < 0``, or ``alpha >= 1/2`` with ``|mu pi| < 1``."""
    return well_posed(rate_sensitivity, np.asarray(mu, dtype=float) * np.asarray(pressure_sensitivity, dtype=float))


def principal_coefficient(b, alpha, beta, eta_s):
    """``Q(b) = eta_s [(1 - alpha) b^2 - beta b + alpha]/(1 - beta b)`` (Pa s), ``b = cos 2 phi`` in [-1, 1].

    ``rho dlnA/dt = -k^2 Q`` at leading order: the effective viscosity of a wave whose vector makes the angle
    phi with the axis of stretching of D.  ``Q(+-1) = eta_s``; Newtonian (alpha 1, beta 0): ``Q = eta``.
    """
    return eta_s * ((1.0 - alpha) * b * b - beta * b + alpha) / (1.0 - beta * b)


def min_principal_coefficient(alpha, beta, eta_s):
    """``min_b Q = eta_s min(1, (2 alpha - 1 + s)/(1 + s))``, ``s = sqrt(1 - beta^2)``: at
    ``b = beta/(1 + s)`` (where ``alpha < 1``); -inf where ``|beta| >= 1``.  Negative: ill-posed."""
    alpha, beta, eta_s = (np.asarray(v, dtype=float) for v in (alpha, beta, eta_s))
    s = np.sqrt(np.clip(1.0 - beta * beta, 0.0, None))
    q = eta_s * np.minimum(1.0, (2.0 * alpha - 1.0 + s) / (1.0 + s))
    return np.where(np.abs(beta) < 1.0, q, -np.inf)


def shear_rate_term(theta, gamma_dot, beta):
    """The O(1) rate (1/s) of a Kelvin mode of the simple shear ``u = (gamma_dot y, 0)`` at uniform p:

    ``Lambda0 = gamma_dot [sin(2 theta)/2 - 2 beta cos(2 theta) cos^2(theta) / (1 - beta sin(2 theta))]``,
    theta the angle of the wave vector to x.  The first term is the lift-up of the base shear (Orr's
    transient growth: with beta = 0 it keeps the vorticity k A), the second the pressure's share of the
    friction times the pressure that the base shear and the tilting of the wave vector (``dtheta/dt =
    -gamma_dot cos^2 theta``) force.  Only the instantaneous rate: the wave vector turns on the time 1/gamma_dot.
    """
    b, a, c2 = np.sin(2.0 * theta), np.cos(2.0 * theta), np.cos(theta) ** 2
    return gamma_dot * (0.5 * b - 2.0 * beta * a * c2 / (1.0 - beta * b))


def _lab_coefficients(law, gamma_dot, p):
    """``(s, Q(theta), Lambda0(theta))`` on :data:`ANGLES` (a last axis) at states of any shape."""
    gamma_dot, p = np.broadcast_arrays(np.asarray(gamma_dot, dtype=float), np.asarray(p, dtype=float))
    s = sensitivities(law, gamma_dot, p)
    alpha, beta, eta_s = (np.asarray(s[n])[..., None] for n in ("alpha", "beta", "eta_s"))
    q = principal_coefficient(np.sin(2.0 * ANGLES), alpha, beta, eta_s)     # b = sin 2 theta in the lab frame
    return s, q, shear_rate_term(ANGLES, gamma_dot[..., None], beta)


def instantaneous_growth_rate(k, theta, gamma_dot, p, law):
    """``dlnA/dt = -k^2 Q(theta)/rho + Lambda0(theta)`` (1/s) of the Kelvin mode at wave number k (1/m) and angle
    theta to x, in the simple shear ``gamma_dot`` at pressure ``p`` (exact for that base state)."""
    s = sensitivities(law, gamma_dot, p)
    q = principal_coefficient(np.sin(2.0 * theta), s["alpha"], s["beta"], s["eta_s"])
    return -np.asarray(k, dtype=float) ** 2 * q / law.rho + shear_rate_term(theta, gamma_dot, s["beta"])


def growth_rate(k, gamma_dot, p, law):
    """``max_theta`` of :func:`instantaneous_growth_rate` (1/s) at each wave number ``k`` (1/m), one state.

    Ill-posed state: grows like ``k^2 |min Q|/rho`` without bound.  Well-posed: at most ``max Lambda0`` (k -> 0,
    a transient) and negative beyond :func:`damped_wavelength`'s wave number.
    """
    _, q, lam0 = _lab_coefficients(law, float(gamma_dot), float(p))
    k = np.asarray(k, dtype=float)
    return np.max(-(k[..., None] ** 2) * q / law.rho + lam0, axis=-1)


def damped_wavenumber(gamma_dot, p, law, chunk=256):
    """``k_c`` (1/m) beyond which every Kelvin mode decays at every instant: ``k_c^2 = max rho Lambda0/Q``.

    inf where the state is ill-posed (``min Q <= 0``: no wavelength is damped), NaN where rigid.
    """
    gamma_dot, p = np.broadcast_arrays(np.asarray(gamma_dot, dtype=float), np.asarray(p, dtype=float))
    g, pf = gamma_dot.ravel(), p.ravel()
    kc = np.empty(g.shape)
    for i in range(0, g.size, chunk):
        s, q, lam0 = _lab_coefficients(law, g[i:i + chunk], pf[i:i + chunk])
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(q > 0.0, law.rho * np.maximum(lam0, 0.0) / q, np.inf)
        ok = well_posed(s["alpha"], s["beta"])
        kc[i:i + chunk] = np.where(np.isnan(s["alpha"]), np.nan, np.where(ok, np.sqrt(np.max(ratio, axis=-1)), np.inf))
    return kc.reshape(gamma_dot.shape)


def damped_wavelength(gamma_dot, p, law):
    """``l_d = 2 pi / k_c`` (m): waves shorter than l_d decay; 0 where ill-posed, NaN where rigid.

    A mesh resolves the cut-off when its shortest wave 2h is below l_d: ``h < l_d/2`` (:func:`converging_mesh`).
    """
    with np.errstate(divide="ignore"):
        return 2.0 * np.pi / damped_wavenumber(gamma_dot, p, law)


def converging_mesh(gamma_dot, p, law):
    """``h* = l_d/2`` (m): the cell size below which a refinement adds only damped waves."""
    return 0.5 * damped_wavelength(gamma_dot, p, law)


def grid_growth_rate(h, gamma_dot, p, law):
    """The leading-order rate ``-k^2 min Q/rho`` (1/s) of the shortest wave of a mesh, ``k = pi/h``: positive
    where ill-posed (growing like 1/h^2), negative where well-posed."""
    s = sensitivities(law, gamma_dot, p)
    q = min_principal_coefficient(s["alpha"], s["beta"], s["eta_s"])
    return -(np.pi / np.asarray(h, dtype=float)) ** 2 * q / law.rho


def kelvin_log_amplification(k0, theta0, duration, gamma_dot, p, law, steps=4000):
    """``ln A(T)/A(0)`` of the Kelvin mode that starts at wave number k0 (1/m), angle theta0 (the exact linear
    evolution in the simple shear: ``k_x`` fixed, ``k_y = k_y0 - gamma_dot k_x t``), trapezoidal rule in t."""
    t = np.linspace(0.0, duration, steps + 1)
    kx, ky = k0 * np.cos(theta0), k0 * np.sin(theta0) - gamma_dot * k0 * np.cos(theta0) * t
    rate = instantaneous_growth_rate(np.hypot(kx, ky), np.arctan2(ky, kx), gamma_dot, p, law)
    return float(np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t)))


def jop_bounds(law, lo=1e-8, hi=1e4, samples=4000):
    """The roots of Barker's ``H(I)`` of the unfloored ``mu(I) p`` (no floor, kappa0 = 0), on a log grid then
    bisection: the ends of the well-posed interval(s) of I."""
    I = np.geomspace(lo, hi, samples)
    h = _barker_h(I, law)
    roots = []
    for i in np.nonzero(np.diff(np.sign(h)))[0]:
        a, b = I[i], I[i + 1]
        for _ in range(80):
            m = np.sqrt(a * b)
            a, b = (m, b) if np.sign(_barker_h(m, law)) == np.sign(_barker_h(a, law)) else (a, m)
        roots.append(float(np.sqrt(a * b)))
    return roots


def _barker_h(I, law):
    spread = law.mu_2 - law.mu_s
    mu = law.mu_s + spread * I / (I + law.I0)
    nu = I * spread * law.I0 / (I + law.I0) ** 2 / mu
    return hadamard_discriminant(mu, nu, 1.0 - 0.5 * nu)


def cell_means(triangles, node_values):
    """Means over each triangle's three nodes (the archive's node ``pressure`` to its cells)."""
    return np.asarray(node_values, dtype=float)[np.asarray(triangles)].mean(axis=1)


def cell_areas(x, y, triangles):
    """Areas (m^2) of the triangles of a snapshot mesh."""
    return np.abs(geometry.signed_triangle_areas(np.column_stack([x, y]), triangles))


def snapshot_well_posedness(p, strain_rate_norm, law, areas=None, flowing=FLOWING, h=None, speed=None):
    """Well-posedness of the flowing cells of a snapshot: cell pressure ``p`` (Pa), cell ``||D||`` (1/s).

    Flowing: ``||D|| > flowing`` (:data:`FLOWING`).  Returns ``dict(flowing_fraction, ill_posed_fraction,
    ill_posed_low_p, damped_wavelength (percentiles 10/50/90 of l_d over the flowing well-posed cells, m),
    floored_fraction, mask)``: fractions of the flowing area (``areas``; cell counts without),
    ``ill_posed_low_p`` the ill-posed share at p < 100 Pa; with ``h`` (m) ``grid_growth``, the median rate of
    the ill-posed cells at the cell size h (1/s); with the cell ``speed`` (m/s) ``ill_posed_energy``, their share
    of the flowing cells' kinetic energy.
    """
    p, D = np.asarray(p, dtype=float), np.asarray(strain_rate_norm, dtype=float)
    w = np.ones_like(D) if areas is None else np.asarray(areas, dtype=float)
    flow = D > flowing
    g = gamma_dot_of(np.where(flow, D, 1.0))
    s = sensitivities(law, g, p)
    ill = flow & ~well_posed(s["alpha"], s["beta"])
    share = (lambda m: float(w[m].sum() / w[flow].sum())) if flow.any() else (lambda m: float("nan"))
    out = dict(flowing_fraction=float(w[flow].sum() / w.sum()), ill_posed_fraction=share(ill),
               ill_posed_low_p=share(ill & (p < 100.0)), floored_fraction=share(flow & s["floored"]), mask=ill)
    good = flow & ~ill
    ld = damped_wavelength(g[good], p[good], law) if good.any() else np.array([np.nan])
    out["damped_wavelength"] = tuple(float(v) for v in np.percentile(ld, [10, 50, 90]))
    if h is not None:
        out["grid_growth"] = float(np.median(grid_growth_rate(h, g[ill], p[ill], law))) if ill.any() else float("nan")
    if speed is not None:
        energy = w * np.asarray(speed, dtype=float) ** 2
        out["ill_posed_energy"] = float(energy[ill].sum() / energy[flow].sum()) if flow.any() else float("nan")
    return out


def snapshot_cells(ds, k):
    """``(p, ||D||, areas, speed)`` of the cells of snapshot k of an archive (``xr.open_dataset`` of a
    collapse.nc): the node ``pressure`` and ``speed`` averaged over each cell, the cell-mean
    ``strain_rate_norm``, the cell areas."""
    m = f"mesh{k}"
    triangles = ds[f"{m}_face_nodes"].values
    return (cell_means(triangles, ds[f"{m}_pressure"].values), np.asarray(ds[f"{m}_strain_rate_norm"].values),
            cell_areas(ds[f"{m}_node_x"].values, ds[f"{m}_node_y"].values, triangles),
            cell_means(triangles, ds[f"{m}_speed"].values))


def state_table(law, pressures, strain_rate_norms, h):
    """One row per ``(p, ||D||)``: ``dict(p, D, I, floored, well_posed, min_Q (Pa s), damped_wavelength (m),
    converging_mesh (m), grid_growth (1/s at cell size h))``."""
    rows = []
    for p in pressures:
        for D in strain_rate_norms:
            g = float(gamma_dot_of(D))
            s = sensitivities(law, g, p)
            rows.append(dict(p=float(p), D=float(D), I=float(inertial_number(g, p, law.k)),
                             floored=bool(s["floored"]), well_posed=bool(well_posed(s["alpha"], s["beta"])),
                             min_Q=float(min_principal_coefficient(s["alpha"], s["beta"], s["eta_s"])),
                             damped_wavelength=float(damped_wavelength(g, p, law)),
                             converging_mesh=float(converging_mesh(g, p, law)),
                             grid_growth=float(grid_growth_rate(h, g, p, law))))
    return rows

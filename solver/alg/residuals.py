r"""When one ALG solve has converged: the residuals of the optimality conditions, and the paper's increments.

After step 3 the pair ``(sigma', gamma)`` satisfies the local law (33)
exactly at every DG1 node, and ``(sigma_T, delta)`` the friction law (34)
at every node of a Coulomb part (the proximal maps of step 2 and the
updates of step 3 make it so).  What an iterate can still violate are the
coupling conditions of the splitting, which are the optimality conditions
of the discrete step (26)-(30) (Glowinski & Le Tallec 1989; Boyd et al.
2011, Section 3.3, for ADMM):

- compatibility (primal residual): ``D(u) = gamma`` and ``u_T = delta``;
- equilibrium (dual residual): the momentum residual of ``(u, p, sigma',
  sigma_T)`` in (31) is ``r D*(gamma^n - gamma^{n-1})`` in the volume and
  ``r_f (delta^n - delta^{n-1})`` on the Coulomb parts;
- the coefficients of step 2 are those of the solution: the yield limit
  is evaluated at the relaxed pressure ``p_bar`` and the Coulomb threshold
  at the relaxed normal stress, which must equal the pressure and the
  reaction of the iterate.

Each residual is measured as an acceleration, node by node, in the max
norm (a thin front is a few nodes; a global L2 norm hides it).  A residual
force ``F_i`` at a free velocity dof ``i`` is divided by the mass ``rho M_ii``
it acts on (``M_ii`` the diagonal of the P2 mass), so it is the unbalanced
force per unit mass (m/s^2); a compatibility gap is a velocity (m/s):

.. math::

    a_{eq} = \max_i \frac{|S(r\,\Delta\gamma) + B(r_f\,\Delta\delta)|_i}{\rho M_{ii}}, \quad
    a_{\kappa} = \max_i \frac{|S(\Delta\kappa\, \hat\sigma')|_i}{\rho M_{ii}}, \quad
    a_{\sigma_n} = \max_i \frac{|B(\mu_C |R_n - \sigma_n|)|_i}{\rho M_{ii}},

    v_{gap} = \max_n h_n \|D(u)_n - \gamma_n\|, \quad
    v_{slip} = \max_b |u_T - \delta|

(``S`` the stress matrix ``tau -> -int tau:D(v)``, ``B`` the boundary
matrix ``int t v_T ds`` of each Coulomb part, ``Delta kappa = mu_s |p -
p_bar|`` the error of a yield limit evaluated at the relaxed pressure,
``hat sigma'`` the unit direction of sigma', ``h_n`` the smallest altitude
of the node's cell: a strain-rate error over a cell is a velocity
difference across it).  The solve has converged when the forces are below
``residual_tol`` times the acceleration scale (``g``; ``U^2/L`` without
gravity), every node balanced to ``residual_tol`` of gravity, and the gaps
below ``residual_tol`` times the velocity scale ``U``
(:class:`~solver.alg.settings.AlgorithmSettings`; the Newton step solver
bounds the gaps of a time step by ``residual_tol g dt`` when that is smaller,
:mod:`solver.alg.newton`).  The bound is absolute and per unit mass: a film a
tenth of a millimetre thick is held to the same balance as the bulk (its
friction is of the order of its weight; a relative or an L2 measure let it
slide on unconverged friction).

The paper's criterion (Appendix 7.2, "the difference between the iterates
is small enough") is kept as ``stopping="increments"``: the relative L2
changes of the iterates below ``increment_tol``, for comparison.
"""
from __future__ import annotations

import functools
import time

import numpy as np

from solver.physics import constitutive as law

#: The optimality residuals (max norms: forces per unit mass in m/s^2, gaps in m/s) of :mod:`solver.alg.residuals`,
#: in the order of the history.
OPTIMALITY_RESIDUALS = ("equilibrium", "yield_limit", "friction_threshold", "strain_rate_gap", "slip_gap")
#: The residual forces per unit mass (m/s^2) and the compatibility gaps (m/s) among them.
FORCE_RESIDUALS, GAP_RESIDUALS = OPTIMALITY_RESIDUALS[:3], OPTIMALITY_RESIDUALS[3:]
#: The order in which :meth:`ConvergenceMonitor.record` tests the residuals: the cheapest first.
DECISION_ORDER = ("slip_gap", "strain_rate_gap", "equilibrium", "friction_threshold", "yield_limit")
#: The paper's relative increments (dimensionless, L2 norms), ``stopping="increments"``.
INCREMENTS = ("strain_rate", "stress", "velocity", "slip", "pressure")


class ConvergenceMonitor:
    """The residual histories of one solve and its stopping rule.

    Args:
        settings: the :class:`~solver.alg.settings.AlgorithmSettings`.
        dg1: the :class:`~solver.alg.forms.DG1Projection` (stress matrix, weights, node heights, L2 norms).
        coulomb_parts: the :class:`~solver.alg.coulomb.CoulombBoundary` parts.
        free_mass: ``(dofs, rho M_ii)``: the W indices of the free velocity dofs and their masses (kg/m).
        augmentation: the :class:`~solver.alg.augmentation.Augmentation` (r at the DG1 nodes).
        mu_s: the friction coefficient of the yield limit (9).
        acceleration_tolerance, velocity_tolerance: the bounds of the residual forces per unit
            mass (m/s^2) and of the compatibility gaps (m/s).
        scales: ``(velocity, strain_rate, stress)`` floors of the increments (m/s, 1/s, Pa).
    """

    def __init__(self, settings, dg1, coulomb_parts, free_mass, augmentation, mu_s, acceleration_tolerance,
                 velocity_tolerance, scales):
        self.settings, self.dg1, self.parts, self.mu_s = settings, dg1, coulomb_parts, mu_s
        self.augmentation = augmentation
        self.free_dofs, self.free_mass = free_mass
        self.acceleration_tolerance, self.velocity_tolerance = acceleration_tolerance, velocity_tolerance
        self.velocity_scale, self.strain_rate_scale, self.stress_scale = scales
        self.history = {name: [] for name in OPTIMALITY_RESIDUALS + INCREMENTS}
        #: seconds since the monitor was made, at each record (the cost axis of a convergence history)
        self.elapsed, self._start = [], time.perf_counter()
        self._omega = np.sqrt(dg1.weights.sum())

    def record(self, *, D, gamma, gamma_change, sigma, eta, p, p_bar, friction, u, u_prev, last=False):
        """Append the measures of one iteration; return whether the solve has converged.

        ``D``, ``gamma``, ``gamma_change``, ``sigma`` (n, 3) and ``eta``, ``p``,
        ``p_bar`` (n,) at the DG1 nodes; ``friction`` the
        :class:`~solver.alg.coulomb.FrictionResiduals` summed over the
        Coulomb parts; ``u``, ``u_prev`` the velocity dofs of this and the
        previous iteration; ``last``: the solve's last allowed iteration.

        The measures that decide (those of ``settings.stopping``) are taken in
        order, the cheapest first, and the first one above its bound ends the
        test: the others cannot change the decision and are NaN in the history
        (most iterations of a solve are decided by one measure).  An iteration
        that converges, and the last allowed one, has every measure: they are
        the solve's final residuals.
        """
        measures = _Measures(self, D=D, gamma=gamma, gamma_change=gamma_change, sigma=sigma, p=p, p_bar=p_bar,
                             friction=friction, u=u, u_prev=u_prev)
        s = self.settings
        decisive = INCREMENTS if s.stopping == "increments" else DECISION_ORDER
        can_converge = len(self.history["equilibrium"]) + 1 >= s.min_iterations
        converged = can_converge and all(measures.value(name) <= self._bound(name) for name in decisive)
        for name in self.history:
            self.history[name].append(measures.value(name) if converged or last else measures.known(name))
        self.elapsed.append(time.perf_counter() - self._start)
        return converged

    def _bound(self, name):
        """The bound of a deciding measure: ``residual_tol`` times the acceleration (forces per unit mass) or
        the velocity scale (gaps), or ``increment_tol`` (increments)."""
        if name in FORCE_RESIDUALS:
            return self.acceleration_tolerance
        if name in GAP_RESIDUALS:
            return self.velocity_tolerance
        return self.settings.increment_tol

    def _per_unit_mass(self, force):
        """max |F_i| / (rho M_ii) over the free velocity dofs (m/s^2)."""
        return (np.abs(force[self.free_dofs]) / self.free_mass).max(initial=0.0)

    def arrays(self):
        return {name: np.asarray(values) for name, values in self.history.items()}


class _Measures:
    """The measures of one iteration of :class:`ConvergenceMonitor`, each computed at its first use."""

    def __init__(self, monitor, **arrays):
        self.monitor, self.arrays, self._values = monitor, arrays, {}

    def known(self, name):
        """The measure if it was computed, else NaN."""
        return self._values.get(name, float("nan"))

    def value(self, name):
        if name not in self._values:
            self._values[name] = float(getattr(self, name)())
        return self._values[name]

    @functools.cached_property
    def _gap(self):
        """||D(u) - gamma|| at the DG1 nodes (1/s), shared by the strain-rate gap and increment."""
        return law.tensor_norm(self.arrays["D"] - self.arrays["gamma"])

    # the optimality residuals (m/s^2; the gaps in m/s)
    def strain_rate_gap(self):
        return (self.monitor.dg1.node_heights * self._gap).max(initial=0.0)

    def slip_gap(self):
        return self.arrays["friction"].slip_gap

    def equilibrium(self):
        m, a = self.monitor, self.arrays
        dual = m.dg1.stress_matrix @ (m.augmentation.tensor * a["gamma_change"].ravel())
        for part in m.parts:
            dual += part.slip_residual_force(len(a["u"]))
        return m._per_unit_mass(dual)

    def yield_limit(self):
        m, a = self.monitor, self.arrays
        kappa_error = m.mu_s * np.abs(a["p"] - a["p_bar"])
        sigma = a["sigma"]
        sigma_norm = law.tensor_norm(sigma)
        # the unit direction, 0 where sigma' = 0 (sigma / 1 there: the same values as a masked division, faster)
        direction = sigma / np.where(sigma_norm > 0, sigma_norm, 1.0)[:, None]
        return m._per_unit_mass(m.dg1.stress_matrix @ (kappa_error[:, None] * direction).ravel())

    def friction_threshold(self):
        m, size = self.monitor, len(self.arrays["u"])
        if not m.parts:
            return 0.0
        return m._per_unit_mass(sum(part.threshold_residual_force(size) for part in m.parts))

    # the paper's relative increments (dimensionless)
    def strain_rate(self):
        m, a = self.monitor, self.arrays
        return np.sqrt(m.dg1.weights @ self._gap ** 2) / (m.dg1.l2_norm(a["D"]) + m.strain_rate_scale * m._omega)

    def stress(self):
        m, a = self.monitor, self.arrays
        change = law.tensor_norm(a["gamma_change"])
        return (np.sqrt(m.dg1.weights @ (m.augmentation.nodes * change) ** 2)
                / (m.dg1.l2_norm(a["sigma"]) + m.stress_scale * m._omega))

    def velocity(self):
        m, a = self.monitor, self.arrays
        u = a["u"]
        return np.abs(u - a["u_prev"]).max(initial=0.0) / (np.abs(u).max(initial=0.0) + m.velocity_scale)

    def slip(self):
        m, f = self.monitor, self.arrays["friction"]
        return (np.sqrt(f.change2) / (np.sqrt(f.norm2) + m.stress_scale * np.sqrt(f.length))
                if f.length > 0 else 0.0)

    def pressure(self):
        m, a = self.monitor, self.arrays
        w, p, p_bar = m.dg1.weights, a["p"], a["p_bar"]
        return np.sqrt(w @ (p - p_bar) ** 2) / (np.sqrt(w @ p_bar ** 2) + m.stress_scale * m._omega)

r"""Accelerators of the ALG's fixed-point iteration ``z <- G(z)``: Anderson mixing, Nesterov with restarts.

The augmented Lagrangian iteration (Appendix 7.2) is a fixed-point map of the
multipliers ``z = (sigma', r gamma, sigma_T, r_f delta, p_bar)``; it converges
linearly with a rate close to 1 on the collapse (see
:class:`solver.collapse.scenario.Scenario`).  Anderson mixing of depth ``m`` (Walker &
Ni, SIAM J. Numer. Anal. 49 (2011) 1715) replaces the plain update
``z_{n+1} = G(z_n)`` by

.. math::

    z_{n+1} = G(z_n) - \sum_{j} \gamma_j \,\Delta G_j, \qquad
    \gamma = \arg\min \| f_n - \sum_j \gamma_j \Delta f_j \|,

with ``f = G(z) - z`` and the differences ``Delta`` of the last ``m``
iterations.  It is the same fixed point; only the path to it changes.

Safeguard (the local steps are projections, so ``G`` is only piecewise
smooth): when the residual grows above ``restart_growth`` times the smallest
residual since the last restart, the history is dropped and the plain update
is taken.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from solver.errors import require

#: Nonlinear solver variants: the paper's ALG2 (the reference), ALG2 with Anderson mixing, and with
#: Nesterov's extrapolation and adaptive restart (the fast ADMM of Goldstein et al. 2014).
ACCELERATORS = ("none", "anderson", "nesterov")

#: Initial multipliers of a time step: the previous step's, or extrapolated from the last two.
WARM_STARTS = ("previous", "extrapolated")


class AndersonAcceleration:
    """Type-II Anderson mixing with restarts.

    Args:
        depth: number ``m`` of previous differences kept (>= 1).
        restart_growth: restart when ``||f_n|| > restart_growth * min ||f||``.
        regularisation: relative Tikhonov term of the least-squares problem.

    The vectors passed to :meth:`update` must be in a norm where their
    components are comparable (the caller weights them by the quadrature
    weights and converts them to the same units).
    """

    def __init__(self, depth=5, restart_growth=2.0, regularisation=1e-10):
        require(isinstance(depth, int) and depth >= 1, "anderson_depth", depth, "must be an integer >= 1")
        require(restart_growth > 1.0, "restart_growth", restart_growth, "must be > 1")
        self.depth, self.restart_growth, self.regularisation = depth, restart_growth, regularisation
        self.restarts = 0
        self.reset()

    def reset(self):
        self._dF, self._dG = deque(maxlen=self.depth), deque(maxlen=self.depth)
        self._f_prev = self._g_prev = None
        self._best = np.inf

    def update(self, z, g):
        """Next iterate from the current one ``z`` and its image ``g = G(z)``."""
        f = g - z
        norm = float(np.linalg.norm(f))
        if norm > self.restart_growth * self._best:
            self.reset()
            self.restarts += 1
        self._best = min(self._best, norm)
        if self._f_prev is not None:
            self._dF.append(f - self._f_prev)
            self._dG.append(g - self._g_prev)
        self._f_prev, self._g_prev = f, g
        if not self._dF:
            return g
        F = np.column_stack(self._dF)
        normal = F.T @ F
        normal[np.diag_indices_from(normal)] += self.regularisation * np.trace(normal) + 1e-300
        gamma = np.linalg.solve(normal, F.T @ f)
        return g - np.column_stack(self._dG) @ gamma


class NesterovRestart:
    r"""Nesterov's extrapolation of the multipliers with adaptive restart (fast ADMM).

    Goldstein, O'Donoghue, Setzer & Baraniuk, SIAM J. Imaging Sci. 7 (2014)
    1588, Algorithm 8: with ``z_{n+1} = G(\hat z_n)``,

    .. math::

        \alpha_{n+1} = \tfrac12 (1 + \sqrt{1 + 4\alpha_n^2}), \qquad
        \hat z_{n+1} = z_{n+1} + \frac{\alpha_n - 1}{\alpha_{n+1}} (z_{n+1} - z_n),

    as long as the combined residual ``c_n = ||z_{n+1} - \hat z_n||^2``
    falls by the factor ``eta``; otherwise the momentum restarts
    (``alpha = 1``, ``\hat z = z_{n+1}``).  For a convex problem this is
    the O(1/k^2) rate of Nesterov's method on the dual where it applies and
    never worse than ALG2 where it restarts; Treskatis, Moyers-Gonzalez &
    Price (J. Non-Newtonian Fluid Mech. 2016) use the same idea (FISTA*) for
    Bingham flow.  The fixed point is ALG2's.
    """

    def __init__(self, eta=0.999):
        require(0 < eta < 1, "eta", eta, "must be in (0, 1)")
        self.eta = eta
        self.restarts = 0
        self.reset()

    def reset(self):
        self._alpha, self._z_prev, self._c_prev = 1.0, None, np.inf

    def update(self, z, g):
        """Next point ``\hat z`` from the point ``z`` where G was evaluated and ``g = G(z)``."""
        c = float(np.dot(g - z, g - z))
        if self._z_prev is None or c >= self.eta * self._c_prev:
            if self._z_prev is not None:
                self.restarts += 1
            self._alpha, self._z_prev = 1.0, g
            self._c_prev = c if self._c_prev == np.inf else self._c_prev / self.eta
            return g
        alpha = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * self._alpha ** 2))
        extrapolated = g + (self._alpha - 1.0) / alpha * (g - self._z_prev)
        self._alpha, self._z_prev, self._c_prev = alpha, g, c
        return extrapolated


def accelerator_for(settings):
    """The accelerator of one solve for ``settings.accelerator`` (:data:`ACCELERATORS`):
    a fresh :class:`AndersonAcceleration` or :class:`NesterovRestart`, or ``None`` for the plain ALG."""
    if settings.accelerator == "anderson":
        return AndersonAcceleration(settings.anderson_depth)
    if settings.accelerator == "nesterov":
        return NesterovRestart()
    return None

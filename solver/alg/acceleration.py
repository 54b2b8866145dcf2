r"""The accelerator of the ALG's fixed-point iteration ``z <- G(z)``: Nesterov's extrapolation with restarts.

The augmented Lagrangian iteration (Appendix 7.2) is a fixed-point map of the
multipliers ``z = (sigma', r gamma, sigma_T, r_f delta, p_bar)``; it converges
linearly with a rate close to 1 on the collapse (see
:class:`solver.collapse.scenario.Scenario`).  The accelerator changes the path
to the fixed point, not the fixed point.  (Anderson mixing, which lost to
Nesterov's extrapolation in every measurement of this project, and the
extrapolated warm start, which no measurement needed, were removed; the
measurements are in the docs' dated logs.)
"""
from __future__ import annotations

import numpy as np

from solver.errors import require

#: Nonlinear solver variants: the paper's ALG2 (the reference), and ALG2 with Nesterov's extrapolation and
#: adaptive restart (the fast ADMM of Goldstein et al. 2014).
ACCELERATORS = ("none", "nesterov")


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


#: The accelerator of each name of :data:`ACCELERATORS` (``None``: the plain ALG2).
ACCELERATOR_CLASSES = {"none": None, "nesterov": NesterovRestart}


def accelerator_for(settings):
    """The accelerator of one solve for ``settings.accelerator`` (:data:`ACCELERATOR_CLASSES`):
    a fresh :class:`NesterovRestart`, or ``None`` for the plain ALG."""
    accelerator = ACCELERATOR_CLASSES[settings.accelerator]
    return None if accelerator is None else accelerator()

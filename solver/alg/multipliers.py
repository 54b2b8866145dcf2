r"""The multipliers of the ALG as one vector: the variable of Nesterov's extrapolation.

The iteration of Appendix 7.2 is a fixed-point map of

.. math::

    z = (\sigma',\ r\gamma,\ [\sigma_T,\ r_f\delta]_{\Gamma_b},\ \bar p)

(the multipliers of (33)-(34), in stress units, per Coulomb part, and the
relaxed pressure of the yield limit).  :class:`MultiplierVector` packs and
unpacks it; the accelerator (:mod:`solver.alg.acceleration`) works on the
weighted vector, whose Euclidean norm is an L2 norm in Pa m.
"""
from __future__ import annotations

import numpy as np


class MultiplierVector:
    """Packing of ``(sigma', r gamma, [sigma_T, r_f delta] per Coulomb part, p_bar)``.

    Args:
        sigma_dev, gamma: the DG1 functions of sigma' and gamma (read and written in place).
        r: the augmentation parameter (Pa s) at each DG1 tensor dof (an array the owner updates in place).
        coulomb: the :class:`~solver.alg.coulomb.CoulombBoundary` parts, in order.

    ``p_bar`` (the relaxed pressure at the DG1 nodes) is the caller's array,
    passed to :meth:`vector` and written in place by :meth:`set`.
    """

    def __init__(self, sigma_dev, gamma, r, coulomb):
        self._sigma_dev, self._gamma, self._r, self._coulomb = sigma_dev, gamma, r, coulomb
        self._weights = None

    def update_weights(self, dg_weights):
        """Weights from the lumped DG1 masses and the parts' lumped boundary masses (once per geometry)."""
        w = np.sqrt(dg_weights)
        tensor = (w[:, None] * np.array([1.0, 1.0, np.sqrt(2.0)])[None]).ravel()
        parts = [x for part in self._coulomb for x in part.multiplier_weights()]
        self._weights = np.concatenate([tensor, tensor] + parts + [w])

    def vector(self, p_bar, weighted=True):
        """The current ``z`` (weighted or not)."""
        pieces = [self._sigma_dev.x.array, self._r * self._gamma.x.array]
        for part in self._coulomb:
            pieces += part.multiplier_pieces()
        pieces.append(p_bar)
        z = np.concatenate(pieces)
        return z * self._weights if weighted else z

    def set(self, z, p_bar, weighted=True):
        """Set the multipliers and ``p_bar`` (in place) from ``z``."""
        if weighted:
            z = z / self._weights
        n = len(self._sigma_dev.x.array)
        self._sigma_dev.x.array[:] = z[:n]
        self._gamma.x.array[:] = z[n:2 * n] / self._r
        offset = 2 * n
        for part in self._coulomb:
            offset = part.read_multipliers(z, offset)
        p_bar[:] = z[offset:]

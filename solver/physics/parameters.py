"""The paper's physical constants (Table 1, Section 2.2) and gravity in slope-aligned coordinates.

Every default of a physical parameter elsewhere in the library refers to
:data:`TABLE1`; nothing else writes these numbers.
"""
from __future__ import annotations

import math
import numbers

import numpy as np

from solver.errors import require, require_non_negative

#: Table 1 and Section 2.2 of the paper.
TABLE1 = dict(mu_s=0.48, mu_2=0.73, I0=0.279, k=0.035, rho=1550.0, g=9.81,
              mu_b=0.48, mu_w=0.18, eta_min=0.1, eta_f=0.1)


def gravity_vector(theta_deg=0.0, g=TABLE1["g"]):
    """Gravity in slope-aligned coordinates (x down the bed, y normal to it), m/s^2.

    ``f = g (sin theta, -cos theta)`` for a bed inclined at ``theta`` degrees.
    """
    require(_is_real(theta_deg) and -90.0 < theta_deg < 90.0,
            "theta", theta_deg, "slope angle must be in (-90, 90) degrees")
    require_non_negative("g", g)
    t = np.deg2rad(theta_deg)
    return np.array([g * np.sin(t), -g * np.cos(t)])


def finite_pair(key, value, unit):
    """``value`` (a list, tuple or array of two finite real numbers) as a float array (2,); else
    :class:`~solver.errors.ParameterError` naming ``key`` (a string, a bool, NaN or a third entry is refused)."""
    items = value.tolist() if isinstance(value, np.ndarray) else value
    require(isinstance(items, (list, tuple)) and len(items) == 2 and all(_is_real(v) for v in items),
            key, value, f"must be two finite numbers ({unit})")
    return np.asarray(value, dtype=float)


def _is_real(value):
    """A finite real number, numpy's included; not a bool (``True`` is no angle or speed)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) and math.isfinite(value)

"""The paper's physical constants (Table 1, Section 2.2) and gravity in slope-aligned coordinates.

Every default of a physical parameter elsewhere in the library refers to
:data:`TABLE1`; nothing else writes these numbers.
"""
from __future__ import annotations

import numpy as np

from solver.errors import require, require_non_negative

#: Table 1 and Section 2.2 of the paper.
TABLE1 = dict(mu_s=0.48, mu_2=0.73, I0=0.279, k=0.035, rho=1550.0, g=9.81,
              mu_b=0.48, mu_w=0.18, eta_min=0.1, eta_f=0.1)


def gravity_vector(theta_deg=0.0, g=TABLE1["g"]):
    """Gravity in slope-aligned coordinates (x down the bed, y normal to it), m/s^2.

    ``f = g (sin theta, -cos theta)`` for a bed inclined at ``theta`` degrees.
    """
    require(isinstance(theta_deg, (int, float)) and -90.0 < theta_deg < 90.0,
            "theta", theta_deg, "slope angle must be in (-90, 90) degrees")
    require_non_negative("g", g)
    t = np.deg2rad(theta_deg)
    return np.array([g * np.sin(t), -g * np.cos(t)])

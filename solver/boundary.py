"""Boundary conditions, one kind per physical condition, selectable per tagged boundary part.

Kinds (Section 2.3 and Appendix 7 of Ionescu et al. 2015):

* :class:`StressFree` -- ``sigma n = 0``, eq. (21): the free surface.
  Every exterior facet that carries no tag is stress free.
* :class:`Traction` -- prescribed surface traction ``sigma n = t`` (Pa).
* :class:`NoSlip` -- adherence, ``u = 0``.
* :class:`Velocity` -- prescribed velocity (Dirichlet data, m/s), e.g. a moving lid.
* :class:`FrictionlessSlip` -- no penetration ``u.n = 0`` with zero
  tangential stress (a frictionless rigid wall, e.g. the gate).
* :class:`CoulombFriction` -- no penetration and Coulomb friction, eq. (20),
  regularised as eq. (25) with the friction viscosity ``eta_f``.

No-penetration conditions are imposed on the normal velocity component, so
their boundary parts must be straight and aligned with x or y: in the
slope-aligned coordinates of the paper, the bed, the walls and the gate are.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Union

import numpy as np

from .errors import ParameterError, require, require_non_negative, require_positive
from .rheology import TABLE1


@dataclass(frozen=True)
class StressFree:
    """Stress-free surface ``sigma n = 0``, eq. (21)."""


@dataclass(frozen=True)
class Traction:
    """Prescribed traction ``sigma n = value`` in Pa.

    ``value`` is a pair of numbers or a UFL vector expression (e.g. built
    from ``ufl.SpatialCoordinate``) on the problem's mesh.
    """

    value: Any


@dataclass(frozen=True)
class NoSlip:
    """Adherence ``u = 0`` (the limit mu_C -> infinity of eq. 20)."""


@dataclass(frozen=True)
class Velocity:
    """Prescribed velocity ``u = value`` in m/s.

    ``value`` is a pair of numbers or a callable ``f(x) -> array (2, N)``
    as accepted by ``dolfinx.fem.Function.interpolate``.  It can be changed
    later with ``ViscoplasticProblem.set_boundary_velocity``.
    """

    value: Union[tuple, Callable]


@dataclass(frozen=True)
class FrictionlessSlip:
    """No penetration ``u.n = 0`` and zero tangential stress."""


NoPenetration = FrictionlessSlip


@dataclass(frozen=True)
class CoulombFriction:
    """No penetration and Coulomb friction with coefficient ``mu``, eq. (20) regularised by (25).

    Attributes:
        mu: Coulomb coefficient mu_C (dimensionless): mu_b = 0.48 at the bed,
            mu_w = 0.18 at the upper wall in the paper.
        eta_f: regularisation friction viscosity in Pa s/m (paper: 0.1).
        r_f: augmentation parameter of the friction in Pa s/m; ``None``
            takes the problem's default (see ``AlgorithmSettings``).
    """

    mu: float = TABLE1["mu_b"]
    eta_f: float = TABLE1["eta_f"]
    r_f: Union[float, None] = None

    def __post_init__(self):
        require_non_negative("mu", self.mu)
        require_positive("eta_f", self.eta_f)
        if self.r_f is not None:
            require_positive("r_f", self.r_f)


CONSTRAINS_NORMAL = (NoSlip, Velocity, FrictionlessSlip, CoulombFriction)
KINDS = (StressFree, Traction, NoSlip, Velocity, FrictionlessSlip, CoulombFriction)


def check_condition(tag, condition):
    require(isinstance(condition, KINDS), f"boundary_conditions[{tag}]", condition,
            "must be one of " + ", ".join(k.__name__ for k in KINDS))


def axis_aligned_normal(mesh, facets, tag):
    """Outward normal of a straight, axis-aligned boundary part: (axis, sign).

    ``axis`` is 0 for a normal along x, 1 along y; ``sign`` is +1 or -1.
    Raises :class:`ParameterError` if the part is not straight and aligned
    with x or y, since its no-penetration condition is imposed on one
    velocity component.
    """
    from .meshtools import cell_nodes, facet_cells, facet_nodes
    x = mesh.geometry.x[:, :2]
    coords = x[facet_nodes(mesh, facets)]
    edge = coords[:, 1, :] - coords[:, 0, :]
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1) / np.linalg.norm(edge, axis=1)[:, None]
    # an exterior facet has one cell: orient the normal away from its midpoint
    cell_mid = x[cell_nodes(mesh)[facet_cells(mesh, facets)]].mean(axis=1)
    normal *= np.sign(np.einsum("ij,ij->i", normal, coords.mean(axis=1) - cell_mid))[:, None]
    for axis in (0, 1):
        if np.all(np.abs(normal[:, axis]) > 1.0 - 1e-10):
            signs = np.sign(normal[:, axis])
            if np.all(signs == signs[0]):
                return axis, int(signs[0])
    raise ParameterError(f"boundary_conditions[{tag}]", "no-penetration",
                         "the boundary part must be straight and aligned with x or y "
                         "(one outward normal +-e_x or +-e_y) to impose u.n = 0")

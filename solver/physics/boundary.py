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

from solver.errors import ParameterError, require, require_non_negative, require_positive
from solver.physics.parameters import TABLE1, finite_pair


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

    def __post_init__(self):
        # checked here, not when the forms are compiled: a UFL error there names neither the part nor the value
        shape = getattr(self.value, "ufl_shape", None)
        if shape is None:
            try:
                finite_pair("Traction.value", self.value, "Pa")
            except ParameterError as err:
                raise ParameterError(err.key, err.value, err.rule + " or a UFL vector expression") from None
        else:
            require(shape == (2,), "Traction.value", str(self.value)[:80],
                    f"a UFL expression must be a 2-D vector (its shape is {shape})")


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

    def __post_init__(self):
        # a NaN lid would run the whole iteration before failing on NaN residuals; a callable's values are
        # checked when the problem interpolates them (solver.alg.arguments.check_prescribed_velocities)
        if not callable(self.value):
            try:
                finite_pair("Velocity.value", self.value, "m/s")
            except ParameterError as err:
                raise ParameterError(err.key, err.value, err.rule + " or a callable x -> (2, N) array") from None


@dataclass(frozen=True)
class FrictionlessSlip:
    """No penetration ``u.n = 0`` and zero tangential stress."""


NoPenetration = FrictionlessSlip


@dataclass(frozen=True)
class CoulombFriction:
    """No penetration and Coulomb friction with coefficient ``mu``, eq. (20) regularised by (25).

    Attributes:
        mu: Coulomb coefficient mu_C of eq. (20) (dimensionless; required):
            the paper's mu_b = 0.48 at the bed and mu_w = 0.18 at the upper
            wall (scenario keys, :data:`~solver.physics.parameters.TABLE1`).
        eta_f: regularisation friction viscosity in Pa s/m (paper: 0.1).
        r_f: augmentation parameter of the friction in Pa s/m; ``None``
            takes the problem's default (see ``AlgorithmSettings``).
    """

    mu: float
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

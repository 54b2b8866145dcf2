"""The rheology of Ionescu et al. (2015): its parameters and the two viscosity laws (eqs. 7-18), and Bingham's."""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields


from solver.physics import constitutive as law
from solver.errors import require, require_field_types, require_non_negative, require_positive
from solver.physics.parameters import TABLE1

LAWS = ("constant", "mu_i", "bingham")
#: What eta_min floors (law "mu_i"): the rate-dependent viscosity of eq. (14), the yield stress added to it
#: (the paper's), or the total effective viscosity (Lagrée, Staron & Popinet 2011, and Basilisk).
VISCOSITY_FLOORS = ("rate", "total")


@dataclass(frozen=True)
class RheologyParameters:
    """Parameters of the Drucker–Prager viscoplastic fluid, eqs. (7), (9), and its viscosity law.

    Attributes:
        law: ``"constant"`` (Drucker–Prager fluid, eq. 18, viscosity ``eta``
            and the pressure-dependent yield limit ``kappa0 + mu_s p``: mu_s
            defaults to the paper's 0.48), ``"mu_i"`` (variable viscosity,
            eq. 14, equivalent to the mu(I) rheology, eqs. 11-12; the
            default, with Table 1's values) or ``"bingham"`` (a Bingham
            fluid: viscosity ``eta``, yield limit ``kappa0``; mu_s is 0,
            and a mu_s other than 0 or the default is refused).
        mu_s: static friction coefficient mu_s = tan(delta_s) of the yield limit (9).
        mu_2: limiting friction coefficient of mu(I) at large I (11).
        I0: constant I_0 of mu(I) (dimensionless).
        k: ``d sqrt(rho_s)`` in kg^1/2 m^-1/2.
        eta: constant viscosity in Pa s (law ``"constant"``).
        eta_min: viscosity floor in Pa s (law ``"mu_i"``; Section 2.4).
        viscosity_floor: what eta_min floors (law ``"mu_i"``): ``"rate"``, the
            viscosity of eq. (14), with the yield stress kappa added (the
            paper's: the stress norm is ``kappa + 2 max(eta, eta_min) ||D||``),
            or ``"total"``, the total effective viscosity ``mu(I) p / (2 ||D||)``
            (Lagrée et al. 2011: the norm is ``max(mu(I) p, 2 eta_min ||D||)``,
            :func:`~solver.physics.constitutive.total_viscosity_floor`).
        kappa0: cohesion kappa_0 in Pa (0 for dry granular matter).
    """

    law: str = "mu_i"
    mu_s: float = TABLE1["mu_s"]
    mu_2: float = TABLE1["mu_2"]
    I0: float = TABLE1["I0"]
    k: float = TABLE1["k"]
    eta: float = 1.0
    eta_min: float = TABLE1["eta_min"]
    viscosity_floor: str = "rate"
    kappa0: float = 0.0

    def __post_init__(self):
        require_field_types(self)
        require(self.law in LAWS, "law", self.law, f"must be one of {LAWS}")
        require(self.viscosity_floor in VISCOSITY_FLOORS, "viscosity_floor", self.viscosity_floor,
                f"must be one of {VISCOSITY_FLOORS}")
        require(self.viscosity_floor == "rate" or self.law == "mu_i", "viscosity_floor", self.viscosity_floor,
                "only the mu(I) law (law: mu_i) has a viscosity floor")
        require_non_negative("mu_s", self.mu_s)
        require_non_negative("kappa0", self.kappa0)
        if self.law == "bingham":
            require(self.mu_s in (0.0, TABLE1["mu_s"]), "mu_s", self.mu_s,
                    "a Bingham fluid's yield limit is kappa0 alone: mu_s is 0 (use law 'constant' for mu_s > 0)")
            object.__setattr__(self, "mu_s", 0.0)
        if self.law in ("constant", "bingham"):
            require_positive("eta", self.eta)
        else:
            require_non_negative("mu_2", self.mu_2)
            require(self.mu_2 >= self.mu_s, "mu_2", self.mu_2,
                    f"must be >= mu_s = {self.mu_s} (eq. 11)")
            require_positive("I0", self.I0)
            require_positive("k", self.k)
            require_positive("eta_min", self.eta_min)

    def rheology_parameters(self):
        return {f.name: getattr(self, f.name) for f in fields(RheologyParameters)}


@dataclass(frozen=True)
class Rheology(RheologyParameters):
    """The constitutive law of Ionescu et al. (2015) for given :class:`RheologyParameters`."""

    def yield_limit(self, p):
        """kappa(p) in Pa, eq. (9)."""
        return law.yield_limit(p, self.kappa0, self.mu_s)

    def viscosity(self, strain_rate_norm, p):
        """eta(||D||, p) in Pa s: eq. (18) (also Bingham's) or eq. (14) with the floor eta_min."""
        if self.law in ("constant", "bingham"):
            return law.constant_viscosity(strain_rate_norm, self.eta)
        return law.mu_i_viscosity(strain_rate_norm, p, self.mu_s, self.mu_2,
                                  self.I0, self.k, self.eta_min)

    def local_law(self, strain_rate_norm, p):
        """``(eta, kappa)`` of the local step (33) at ``(||D||, p)``: eta(||D||, p) and kappa(p), or with the
        total viscosity floored (``viscosity_floor: total``)."""
        kappa = self.yield_limit(p)
        if self.law != "mu_i" or self.viscosity_floor == "rate":
            return self.viscosity(strain_rate_norm, p), kappa
        eta = law.mu_i_viscosity(strain_rate_norm, p, self.mu_s, self.mu_2, self.I0, self.k, 0.0)
        return law.total_viscosity_floor(strain_rate_norm, eta, kappa, self.eta_min)

    @property
    def floor_of_augmentation(self):
        """The smallest viscosity (Pa s) a local augmentation parameter is built from: eta_min under a total
        floor, where eta of eq. (14) is not floored where the yield stress dominates; 0 otherwise."""
        return self.eta_min if self.law == "mu_i" and self.viscosity_floor == "total" else 0.0

    @property
    def reference_viscosity(self):
        """A viscosity scale in Pa s for default augmentation parameters."""
        return self.eta if self.law in ("constant", "bingham") else max(self.eta_min, 1.0)

    def derived_fields(self, D, p, sigma_dev):
        """Output fields at nodes from ``D`` (n, 3), ``p`` (n,), ``sigma'`` (n, 3).

        Returns a dict with ``strain_rate_norm`` (||D||, 1/s), ``viscosity``
        (Pa s), ``yield_limit`` (Pa), ``stress_norm`` (||sigma'||, Pa),
        ``yield_function`` (F, Pa), ``inertial_number`` (I, eq. 10) and
        ``friction_coefficient`` (mu(I), eq. 11; only where the law is mu(I)
        parameterised, i.e. always computed from mu_s, mu_2, I0, k).
        """
        D_norm = law.tensor_norm(D)
        kappa = self.yield_limit(p)
        I = law.inertial_number(D_norm, p, self.k)
        return dict(
            strain_rate_norm=D_norm,
            viscosity=self.local_law(D_norm, p)[0],
            yield_limit=kappa,
            stress_norm=law.tensor_norm(sigma_dev),
            yield_function=law.yield_function(sigma_dev, kappa),
            inertial_number=I,
            friction_coefficient=law.friction_coefficient_mu_i(I, self.mu_s, self.mu_2, self.I0),
        )

    def as_dict(self):
        return asdict(self)

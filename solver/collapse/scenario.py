"""A granular-collapse scenario: every setting of one run, with the paper's values as defaults.

Units are SI (m, s, Pa, Pa s, kg/m^3) and angles in degrees.  A scenario is
built from a flat mapping (one config entry) with :meth:`Scenario.from_dict`;
an unknown key or a value that breaks a rule raises
:class:`~solver.errors.ParameterError` naming the key, the value and the rule.
The rules are those of a config entry: each key's limits, enum and type are
the schema's (``config/schema.yaml``, :mod:`solver.collapse.schema`), then
the rules between keys are :class:`Scenario`'s.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, fields
from typing import Optional

from solver.alg.settings import AlgorithmSettings
from solver.collapse.presets import PRESET_KEYS, presets
from solver.collapse.schema import check_scenario_value, retired_key_hint, scenario_properties, short
from solver.errors import ParameterError, require, require_field_types
from solver.physics.parameters import TABLE1
from solver.physics.boundary import CoulombFriction, NoSlip
from solver.physics.rheology import Rheology, RheologyParameters


#: The time-step controls (the schema's enum of ``dt_control``).
DT_CONTROLS = tuple(scenario_properties()["dt_control"]["enum"])
#: The viscosity laws of a collapse (the paper's; :class:`~solver.physics.rheology.Rheology` also has Bingham's;
#: the schema's enum of ``law``).
SCENARIO_LAWS = tuple(scenario_properties()["law"]["enum"])

#: Scenario keys that are fields of :class:`~solver.alg.settings.AlgorithmSettings` (same names, same rules).
ALGORITHM_KEYS = ("r", "residual_tol", "increment_tol", "max_iterations", "min_iterations", "pressure_relaxation",
                  "accelerator", "factorisation", "multiplier_points", "stopping", "augmentation",
                  "friction_augmentation", "step_solver")

#: The fields of :class:`~solver.alg.settings.AlgorithmSettings` that are not scenario keys: a collapse sets them
#: itself (the convergence floors from h0, :class:`~solver.collapse.domain.MaterialDomain`; omega_n from the
#: recovery policy, :class:`~solver.collapse.recovery.RecoveryPolicy`; r_f from ``friction_augmentation``; a
#: failed solve raises, for the recovery to retry it).
NOT_SCENARIO_KEYS = ("r_f", "velocity_scale", "strain_rate_scale", "stress_scale", "raise_on_failure",
                     "normal_stress_relaxation")

#: The augmented Lagrangian settings of a collapse run (not in the paper; see :class:`Scenario`).
COLLAPSE_ALGORITHM = AlgorithmSettings(r=100.0, residual_tol=1e-2, increment_tol=1e-3, max_iterations=1000,
                                       min_iterations=1,
                                       pressure_relaxation=0.3, friction_augmentation="spectral",
                                       augmentation="local", stopping="residuals", accelerator="nesterov")


@dataclass(frozen=True)
class Scenario(RheologyParameters):
    """Settings of one collapse run (Sections 2.2-2.4 and 3 of the paper).

    Geometry: the column fills ``0 <= x <= r0``, ``0 <= y <= h0`` in
    slope-aligned coordinates (x along the bed from the upper wall, y
    normal to it), on a bed inclined at ``theta`` degrees that extends to
    ``x = bed_length``.

    The augmented Lagrangian settings are not in the paper.  Each step is
    solved to its optimality conditions (``stopping = "residuals"``,
    :mod:`solver.alg.residuals`): every velocity node balanced to
    ``residual_tol = 1e-2`` of gravity, the compatibility gaps below
    ``residual_tol`` of the velocity scale; the iterations per step are an
    output.  ``increment_tol = 1e-3`` is the bound of the paper's increments
    (``stopping = "increments"``, the ``paper`` preset).  Three choices
    make that affordable and robust on the thin front (measured in
    docs/numerics.md, Rest and the thin front):

    - ``augmentation = "local"``: r set cell by cell from the viscosity,
      the cell height and dt (:mod:`solver.alg.augmentation`), instead of
      one r = 100 Pa s (kept as the value of ``r`` for ``"uniform"``);
    - ``friction_augmentation = "spectral"``: the Coulomb parts' r_f facet
      by facet from the facet length and the depth of material above it;
    - ``accelerator = "nesterov"``: Nesterov's extrapolation of the
      multipliers with adaptive restart (:mod:`solver.alg.acceleration`).
      The first step at paper resolution needs 154 iterations with it and
      2 131 without (the yield limit of the resting column converges at
      ALG2's O(1/sqrt(k)) rate).

    ``pressure_relaxation = 0.3`` damps the feedback of the step-1 pressure
    on kappa(p) (same converged solution); with 1 the equilibrium residual
    stagnates at 20 m/s^2 within the first 7 steps at paper resolution.
    The paper's scheme (``stopping = "increments"``, ``augmentation =
    "uniform"``, ``friction_augmentation = "volume"``, ``accelerator =
    "none"``) needs ``min_iterations`` of about 60: its increments are small
    long before the error is, and with fewer iterations the thin front is
    under-converged and does not stop (coarse collapses, h_min 1 cm, dt
    2 ms, r_f against the minimum: 16 deg, eta = 1: 1.35 / 1.03 / 0.758 /
    0.748 m for 5 / 10 / 20 / 40; 0 deg, mu(I): still flowing at 1.5 s for
    20, 0.2802 / 0.2799 m for 60 / 120).

    The local step (33) acts at the points of the degree-2 rule
    (``multiplier_points = "gauss"``, :class:`~solver.alg.forms.DG1Projection`):
    a resting mass stays at rest (at the vertices, the paper's
    ``"vertices"``, the coarse 16 deg mu(I) collapse still slides at
    0.46 m/s at 1.6 s).

    Each step starts from the previous step's multipliers.  The solver
    variants (``accelerator``, ``stopping``, ...) are measured in the
    speed-against-error study (``config/config.yaml: speed_vs_error``,
    docs/performance.md).

    Time-step control (``dt_control``; default ``"courant"``; the paper's
    is ``"fixed"``): ``"courant"`` takes steps of ``2^j dt`` up to ``dt_max``
    such that ``2^j dt U <= courant h_min``, with ``U`` the largest speed of
    the last step (at least the gate speed while the gate is down); a step
    at most doubles the previous one, ends on the grid of ``dt`` and ends
    at each snapshot time.  At paper resolution (h_min 3.3 mm) it takes
    1 ms steps while the mass is fast and 2-4 ms while it spreads and
    stops: 26-29 % fewer steps than ``"fixed"`` for a runout within 0.2 %
    of it.  ``courant = 0.5`` halves the steps for 0.25 % of runout, but the
    refined mu_b = 4.8 hard case blows up with it at 0.2 s (docs/measurements.md,
    Steps by the Courant control).
    """

    name: str = "collapse"
    # the preset of the numerics (solver.collapse.presets): the values of the keys it sets that the entries
    # do not set themselves
    numerics: str = "default"
    # geometry (m, degrees)
    r0: float = 0.20
    h0: float = 0.14
    theta: float = 0.0
    bed_length: float = 1.0
    # material (Table 1); the rheology keys law, mu_s, mu_2, I0, k, eta,
    # eta_min, kappa0 come from RheologyParameters
    rho: float = TABLE1["rho"]
    g: float = TABLE1["g"]
    # boundaries
    bed: str = "coulomb"            # "coulomb" or "adherence"
    mu_b: float = TABLE1["mu_b"]
    mu_w: float = TABLE1["mu_w"]
    eta_f: float = TABLE1["eta_f"]
    gate: bool = True
    gate_speed: float = 2.3         # V_b, m/s
    # mesh (Section 3)
    h_min: float = 0.0033
    h_max: float = 0.01
    remesh_every: int = 25          # steps; 0 = only on quality
    remesh_quality: float = 0.25    # remesh when the worst triangle is below this shape quality
    size_pressure: Optional[float] = None   # p_ref of the size field, Pa (default rho g h0 / 2)
    size_speed: float = 0.2         # u_ref of the size field, m/s
    # time (s)
    dt: float = 1e-3                # the time step ("fixed"), or the smallest one ("courant")
    dt_control: str = "courant"     # "courant": dt = 2^j dt <= dt_max with 2^j dt U <= courant h_min; or "fixed"
    courant: float = 0.25           # Courant number of the "courant" control (U: max |u|, or the gate speed)
    dt_max: float = 0.004           # largest step of the "courant" control
    t_max: float = 2.0
    snapshot_times: tuple = (0.06, 0.18, 0.3, 0.5, 0.76)
    # stop rules (m/s)
    front_stop_speed: float = 0.01
    rest_speed: float = 0.005
    # augmented Lagrangian (see the docstring): the config's keys of ALGORITHM_KEYS
    algorithm: AlgorithmSettings = COLLAPSE_ALGORITHM

    def __post_init__(self):
        require_field_types(self)   # the type of every field first: "must be a number" before any limit
        require(isinstance(self.algorithm, AlgorithmSettings), "algorithm", self.algorithm,
                "must be a solver.AlgorithmSettings")
        # the limits, enum and type of each key are the schema's: one set of rules for a config entry and for
        # a Scenario built in Python (the ALG keys read through self.algorithm, as the config writes them);
        # each key alone before the rules between keys, as the config check orders them
        for key in self.keys():
            if key != "name":
                check_scenario_value(key, getattr(self, key))
        super().__post_init__()     # the rheology's rules (mu_2 >= mu_s, ...)
        # the rules between keys of a collapse
        require(self.bed_length > self.r0, "bed_length", self.bed_length, f"must exceed r0 = {self.r0} m")
        require(self.h_max >= self.h_min, "h_max", self.h_max, f"must be >= h_min = {self.h_min} m")
        require(self.h_min <= min(self.r0, self.h0) / 4, "h_min", self.h_min,
                "must resolve the column: h_min <= min(r0, h0)/4")
        # a tolerance the stopping rule does not use would be silently ignored: it stays at its default
        unused = {"residuals": "increment_tol", "increments": "residual_tol"}[self.stopping]
        default = getattr(COLLAPSE_ALGORITHM, unused)
        require(getattr(self, unused) == default, unused, getattr(self, unused),
                f"unused by stopping = {self.stopping!r} (numerics: {self.numerics}): leave it at its default "
                f"{default:g}, or set the tolerance of that rule, "
                f"{'residual_tol' if unused == 'increment_tol' else 'increment_tol'}")
        require(self.dt < self.t_max, "dt", self.dt, f"must be smaller than t_max = {self.t_max} s")
        require(self.dt_max >= self.dt, "dt_max", self.dt_max, f"must be >= dt = {self.dt} s")
        times = tuple(sorted(float(t) for t in self.snapshot_times))
        # one comparison with the largest time: linear (the schema has refused a time <= 0 and over 200 times)
        require(not times or times[-1] <= self.t_max, "snapshot_times", short(list(self.snapshot_times)),
                f"every time must be in (0, t_max = {self.t_max} s]")
        object.__setattr__(self, "snapshot_times", times)

    def __getattr__(self, name):
        # the ALG keys read as scenario keys, as in the config (one value: self.algorithm's)
        if name in ALGORITHM_KEYS and "algorithm" in self.__dict__:
            return getattr(self.__dict__["algorithm"], name)
        raise AttributeError(f"'Scenario' object has no attribute {name!r}")

    def bed_condition(self):
        """The bed's boundary condition: Coulomb friction mu_b (eq. 20) or adherence."""
        if self.bed == "adherence":
            return NoSlip()
        return _friction("mu_b", self.mu_b, self.eta_f)

    def wall_condition(self):
        """The upper wall's boundary condition: Coulomb friction mu_w (eq. 20)."""
        return _friction("mu_w", self.mu_w, self.eta_f)

    @property
    def rheology(self) -> Rheology:
        return Rheology(**self.rheology_parameters())

    @property
    def gate_lift_time(self):
        """t_b = h0 / V_b (s): when the gate's lower edge clears the column (0 without gate)."""
        return self.h0 / self.gate_speed if self.gate else 0.0

    @property
    def pressure_scale(self):
        return self.size_pressure or self.rho * self.g * math.cos(math.radians(self.theta)) * self.h0 / 2

    @classmethod
    def keys(cls):
        """Every scenario key of a config entry (the ALG keys flat, as in the config)."""
        return [f.name for f in fields(cls) if f.name != "algorithm"] + list(ALGORITHM_KEYS)

    @classmethod
    def defaults(cls):
        """``{key: default}`` of every scenario key (lists for tuples), as the schema documents them."""
        values = {f.name: f.default for f in fields(cls) if f.name != "algorithm"}
        values.update({key: getattr(COLLAPSE_ALGORITHM, key) for key in ALGORITHM_KEYS})
        return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}

    @classmethod
    def from_dict(cls, entries, name=None):
        """Build from a flat mapping of scenario keys; unknown keys are rejected with the list of known ones."""
        values = dict(entries)
        if name is not None:
            values["name"] = name
        return cls(**values)

    def as_dict(self):
        """Every setting, physics and numerics, each written explicitly (defaults included).

        This mapping is what the pipeline passes to each job (so a run is
        redone when any setting it ran with changes, a default's change
        included) and what each archive, metrics file and checkpoint stores:
        an archive says how it was computed whatever the defaults become, and
        one lacking a setting is refused (:func:`solver.io.archive.scenario_of`).
        """
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "algorithm"}
        out.update({key: getattr(self.algorithm, key) for key in ALGORITHM_KEYS})
        out["snapshot_times"] = list(self.snapshot_times)
        return out

    def replace(self, **changes):
        """A copy with ``changes`` (scenario keys, the ALG keys among them); a change of ``numerics`` gives the
        new preset's values to the keys it sets (:data:`~solver.collapse.presets.PRESET_KEYS`) but those
        ``changes`` sets."""
        entries = self.as_dict()
        if "numerics" in changes:
            entries = {k: v for k, v in entries.items() if k not in PRESET_KEYS}
        return Scenario.from_dict({**entries, **changes})


_dataclass_init = Scenario.__init__


@functools.wraps(_dataclass_init)
def _init(self, *args, **entries):
    """The dataclass' ``__init__``, which also takes the ALG keys flat (``Scenario(min_iterations=20)``):
    they replace those of ``algorithm`` (default :data:`COLLAPSE_ALGORITHM`), whose rules check them.
    An unknown key is refused with the list of known ones (:class:`ParameterError`, as in a config)."""
    known = {f.name for f in fields(Scenario)} | set(ALGORITHM_KEYS)
    for key in entries:
        if key not in known:
            raise ParameterError(key, short(entries[key]), f"unknown scenario key{retired_key_hint(key)}; known keys: "
                                 + ", ".join(sorted(Scenario.keys())))
    if "algorithm" not in entries:      # built from entries (not a copy of a whole scenario): apply the preset
        numerics = entries.get("numerics", "default")
        check_scenario_value("numerics", numerics)
        preset = presets(Scenario.defaults())[numerics]
        entries = {**{key: value for key, value in preset.items() if key not in entries}, **entries}
    changes = {key: entries.pop(key) for key in ALGORITHM_KEYS if key in entries}
    if changes:
        entries["algorithm"] = dataclasses.replace(entries.get("algorithm", COLLAPSE_ALGORITHM), **changes)
    _dataclass_init(self, *args, **entries)


Scenario.__init__ = _init


def _friction(key, mu, eta_f):
    """``CoulombFriction(mu, eta_f)``; its errors name the scenario key (``mu_b`` or ``mu_w``)."""
    try:
        return CoulombFriction(mu=mu, eta_f=eta_f)
    except ParameterError as err:
        raise ParameterError(key if err.key == "mu" else err.key, err.value, err.rule) from None

"""A granular-collapse scenario: every setting of one run, with the paper's values as defaults.

Units are SI (m, s, Pa, Pa s, kg/m^3) and angles in degrees.  A scenario is
built from a flat mapping (one config entry) with :meth:`Scenario.from_dict`;
an unknown key or a value that breaks a rule raises
:class:`~solver.errors.ParameterError` naming the key, the value and the rule.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from typing import Optional

from .acceleration import ACCELERATORS, WARM_STARTS
from .errors import ParameterError, require, require_non_negative, require_positive
from .rheology import TABLE1, Rheology, RheologyParameters


#: Solver variants added after the first study (speed against error): the nonlinear iteration and the
#: time-step control; their defaults are the paper's method (ALG2 from the previous step, a fixed dt).
VARIANT_KEYS = ("accelerator", "anderson_depth", "warm_start", "dt_control", "courant", "dt_max")
DT_CONTROLS = ("fixed", "courant")


@dataclass(frozen=True)
class Scenario(RheologyParameters):
    """Settings of one collapse run (Sections 2.2-2.4 and 3 of the paper).

    Geometry: the column fills ``0 <= x <= r0``, ``0 <= y <= h0`` in
    slope-aligned coordinates (x along the bed from the upper wall, y
    normal to it), on a bed inclined at ``theta`` degrees that extends to
    ``x = bed_length``.

    The augmented Lagrangian settings are not in the paper.  ``r = 100 Pa s``
    is of the order of the stress scale over the strain-rate scale,
    ``rho g h0 / sqrt(g/h0)`` = 250 Pa s: with ``r`` of the order of the
    viscosity (1 Pa s) the stress needs hundreds of iterations to build up
    when the gate opens.  ``pressure_relaxation = 0.3`` damps the feedback
    of the step-1 pressure on kappa(p) (same converged solution); with 1
    the iteration stalls near the yield surface within the first 20 steps.
    ``min_iterations = 60``: the ALG converges linearly with a rate close to
    1, so a small increment (the ``tol`` test) does not mean a small error.
    With fewer iterations the thin front is under-converged and does not
    stop.  Measured on coarse collapses (h_min 1 cm, dt 2 ms), runout r_f
    against the minimum number of iterations per step:
    16 deg, eta = 1: 1.35 / 1.03 / 0.758 / 0.748 m for 5 / 10 / 20 / 40
    (still flowing at t = 2 s for 5 and 10); 0 deg, eta = 1: 0.2306 /
    0.2218 / 0.2208 m for 20 / 60 / 120; 0 deg, mu(I): still flowing at
    1.5 s (0.51 m) for 20, 0.2802 / 0.2799 m for 60 / 120.

    Solver variants (``accelerator``, ``anderson_depth``, ``warm_start``;
    defaults: the paper's ALG2 started from the previous step): measured in
    the speed-against-error study (``config/config.yaml: speed_vs_error``,
    README).  ``warm_start = "extrapolated"`` starts each step from
    ``2 z^{k-1} - z^{k-2}`` of the multipliers; ``accelerator = "anderson"``
    mixes the iterates of a step (converges in 5 instead of 15-67 iterations
    on the steady layer; in the collapse it keeps the mu(I) front from stopping
    at 20 iterations per step).

    Time-step control (``dt_control``; default ``"fixed"``, the paper's):
    ``"courant"`` takes steps of ``2^j dt`` up to ``dt_max`` such that
    ``2^j dt U <= courant h_min``, with ``U`` the largest speed of the last
    step (at least the gate speed while the gate is down); a step at most
    doubles the previous one and ends on the grid of ``dt``.
    """

    name: str = "collapse"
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
    dt_control: str = "fixed"       # "fixed", or "courant": dt = 2^j dt <= dt_max with 2^j dt U <= courant h_min
    courant: float = 0.25           # Courant number of the "courant" control (U: max |u|, or the gate speed)
    dt_max: float = 0.004           # largest step of the "courant" control
    t_max: float = 2.0
    snapshot_times: tuple = (0.06, 0.18, 0.3, 0.5, 0.76)
    # stop rules (m/s)
    front_stop_speed: float = 0.01
    rest_speed: float = 0.005
    # augmented Lagrangian (see the docstring)
    r: float = 100.0
    tol: float = 1e-3
    max_iterations: int = 1000
    min_iterations: int = 60
    pressure_relaxation: float = 0.3
    accelerator: str = "none"       # "none" (the paper's ALG2) or "anderson"
    anderson_depth: int = 5
    warm_start: str = "previous"    # "previous" (reference) or "extrapolated" from the last two steps

    def __post_init__(self):
        super().__post_init__()
        for key in ("r0", "h0", "bed_length", "rho", "g", "h_min", "h_max", "dt", "t_max",
                    "gate_speed", "size_speed", "front_stop_speed", "rest_speed", "tol", "eta_f"):
            require_positive(key, getattr(self, key))
        for key in ("mu_b", "mu_w"):
            require_non_negative(key, getattr(self, key))
        require(isinstance(self.theta, (int, float)) and -90 < self.theta < 90, "theta", self.theta,
                "slope angle must be in (-90, 90) degrees")
        require(self.bed in ("coulomb", "adherence"), "bed", self.bed, "must be 'coulomb' or 'adherence'")
        require(isinstance(self.gate, bool), "gate", self.gate, "must be true or false")
        require(self.bed_length > self.r0, "bed_length", self.bed_length, f"must exceed r0 = {self.r0} m")
        require(self.h_max >= self.h_min, "h_max", self.h_max, f"must be >= h_min = {self.h_min} m")
        require(self.h_min <= min(self.r0, self.h0) / 4, "h_min", self.h_min,
                "must resolve the column: h_min <= min(r0, h0)/4")
        require(self.dt < self.t_max, "dt", self.dt, f"must be smaller than t_max = {self.t_max} s")
        require(isinstance(self.remesh_every, int) and self.remesh_every >= 0, "remesh_every",
                self.remesh_every, "must be an integer >= 0")
        require(0 < self.remesh_quality < 1, "remesh_quality", self.remesh_quality, "must be in (0, 1)")
        require(isinstance(self.max_iterations, int) and self.max_iterations > 0, "max_iterations",
                self.max_iterations, "must be an integer > 0")
        require(isinstance(self.min_iterations, int) and 1 <= self.min_iterations <= self.max_iterations,
                "min_iterations", self.min_iterations, "must be an integer in [1, max_iterations]")
        require(self.accelerator in ACCELERATORS, "accelerator", self.accelerator, f"must be one of {ACCELERATORS}")
        require(isinstance(self.anderson_depth, int) and self.anderson_depth >= 1,
                "anderson_depth", self.anderson_depth, "must be an integer >= 1")
        require(self.warm_start in WARM_STARTS, "warm_start", self.warm_start, f"must be one of {WARM_STARTS}")
        require(self.dt_control in DT_CONTROLS, "dt_control", self.dt_control, f"must be one of {DT_CONTROLS}")
        require_positive("courant", self.courant)
        require_positive("dt_max", self.dt_max)
        require(self.dt_max >= self.dt, "dt_max", self.dt_max, f"must be >= dt = {self.dt} s")
        if self.size_pressure is not None:
            require_positive("size_pressure", self.size_pressure)
        require_positive("r", self.r)
        times = tuple(float(t) for t in self.snapshot_times)
        for t in times:
            require(0 < t <= self.t_max, "snapshot_times", list(self.snapshot_times),
                    f"every time must be in (0, t_max = {self.t_max} s]")
        object.__setattr__(self, "snapshot_times", tuple(sorted(times)))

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
    def from_dict(cls, entries, name=None):
        """Build from a mapping; unknown keys are rejected with the list of known ones."""
        known = {f.name for f in fields(cls)}
        for key in entries:
            if key not in known:
                raise ParameterError(key, entries[key], "unknown scenario key; known keys: "
                                     + ", ".join(sorted(known)))
        values = dict(entries)
        if name is not None:
            values["name"] = name
        return cls(**values)

    def as_dict(self):
        """Every setting, except the solver variants of :data:`VARIANT_KEYS` left at their reference value.

        This mapping is what the pipeline passes to each job (so a changed
        setting reruns its scenario) and what each archive stores; leaving
        the variants out at their defaults keeps both unchanged for runs of
        the reference algorithm made before the variants existed.
        """
        out = dataclasses.asdict(self)
        out["snapshot_times"] = list(self.snapshot_times)
        defaults = {f.name: f.default for f in fields(self)}
        for key in VARIANT_KEYS:
            if out[key] == defaults[key]:
                del out[key]
        return out

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)

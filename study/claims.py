"""The paper's claims, each with the runs it needs, how we measure it, and the tolerance of the verdict.

Each :class:`Claim` quotes Ionescu et al. (2015), names its runs by physics
(:func:`study.selection.matching`), computes our value from the archived NetCDF
files, and passes when that value is within the stated tolerance.  The
tolerances are ours (the paper gives approximate numbers: "about", "almost
the same"); they are written next to each verdict in the report.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, Tuple

import numpy as np

from solver.io.archive import scenario_of, snapshot_meshes
from solver.physics import constitutive
from solver.physics.parameters import TABLE1
from study.markdown import percent
from study.sampling import nearest_state, vertical_profile

ETA1 = dict(law="constant", eta=1.0)
#: A cell is in the flowing region when its strain rate exceeds this (1/s).
FLOWING_STRAIN_RATE = 1.0
#: A point is in the flowing layer when its speed exceeds this (m/s).
FLOWING_SPEED = 0.1


@dataclass(frozen=True)
class Claim:
    key: str
    section: str
    statement: str                 # what the paper says
    roles: Dict[str, dict]         # role -> physics values
    measure: Callable               # (datasets) -> (value, text)
    passes: Callable                # value -> bool
    tolerance: str                 # the pass rule in words
    departure: str = ""            # what our measurements say of a failure (the report shows it when it fails;
                                   # empty: study.report says it is not explained by a measurement yet)


# ------------------------------------------------------------------ measures
def metric(ds, name):
    return float(ds[name])


def state(ds, t):
    """The stored state nearest ``t`` (the final one if the run ended before)."""
    snaps = snapshot_meshes(ds)
    return snaps[nearest_state([s["time"] for s in snaps], t)]


def series_at(ds, name, t):
    """A time-series value at ``t`` (the last one if the run ended before)."""
    times = ds["time"].values
    return float(ds[name].values[min(np.searchsorted(times, t - 1e-9), len(times) - 1)])


def flowing(snap):
    return snap["face"]["strain_rate_norm"] > FLOWING_STRAIN_RATE


def largest(values):
    """Max of a possibly empty selection (NaN if empty: the claim then fails)."""
    return float(np.max(values)) if np.size(values) else float("nan")


def face_values(ds, name, times=None):
    snaps = snapshot_meshes(ds) if times is None else [state(ds, t) for t in times]
    return np.concatenate([s["face"][name] for s in snaps])


def relative(a, b):
    return a / b - 1.0


def flowing_thickness(ds, times):
    """Largest thickness (m) of the layer where ``|u| > FLOWING_SPEED``, over vertical lines and ``times``."""
    best = 0.0
    for t in times:
        snap = state(ds, t)
        for x in np.linspace(0.01, snap["x"].max() - 0.01, 40):
            y, speed = vertical_profile(snap, "speed", x, samples=120)
            moving = np.isfinite(speed) & (speed > FLOWING_SPEED)
            if moving.any():
                best = max(best, y[np.isfinite(speed)].max() - y[moving].min())
    return best


def runout_ratio(d):
    value = relative(metric(d["other"], "runout"), metric(d["reference"], "runout"))
    return value, (f"r_f = {metric(d['other'], 'runout'):.4f} m against {metric(d['reference'], 'runout'):.4f} m: "
                   f"{percent(value)}")


def deposit_difference(d):
    dr = relative(metric(d["other"], "runout"), metric(d["reference"], "runout"))
    dh = relative(metric(d["other"], "final_height"), metric(d["reference"], "final_height"))
    return max(abs(dr), abs(dh)), f"r_f {percent(dr)}, h_f {percent(dh)}"


def front_lead(d, t):
    a, b = series_at(d["other"], "front_position", t), series_at(d["reference"], "front_position", t)
    return a - b, f"x_f at t = {t:g} s: {a:.4f} m without the gate, {b:.4f} m with it"


def _equilibrium(d):
    ds = d["run"]
    rest = metric(ds, "end_time") if ds.attrs["stop_reason"].startswith("at rest") else float("inf")
    return rest, f"at rest (max |u| < {scenario_of(ds).rest_speed} m/s) at {rest:.3f} s; front stopped t_f = " \
                 f"{metric(ds, 'front_stop_time'):.3f} s"


def _speed_076(d):
    v = series_at(d["run"], "max_speed", 0.76)
    return v, f"max |u| = {v:.4f} m/s at t = 0.76 s"


def _height_loss(d):
    s = scenario_of(d["run"])
    v = relative(metric(d["run"], "final_height"), s.h0)
    return v, f"h_f = {metric(d['run'], 'final_height'):.4f} m: {percent(v)} against h0 = {s.h0} m"


def _viscosity_range(d):
    eta = face_values(d["run"], "viscosity")
    return (eta.min(), eta.max()), f"{eta.min():.3f} to {eta.max():.3f} Pa s (cell means, all stored states)"


def _flowing_fraction_within(d, name, lo, hi, t):
    snap = state(d["run"], t)
    values = snap["face"][name][flowing(snap)]
    values = np.where(np.isfinite(values), values, np.inf)   # I is infinite where p = 0: counted as large
    if values.size == 0:
        return 0.0, f"no flowing cells at t = {snap['time']:.2f} s"
    inside = np.mean((values >= lo) & (values <= hi))
    finite = np.isfinite(values)
    return inside, (f"{percent(inside, 0, signed=False)} of the flowing cells (||D|| > {FLOWING_STRAIN_RATE:g} 1/s) at "
                    f"t = {snap['time']:.2f} s have {lo:g} <= {name} <= {hi:g}; 5-95 %: "
                    f"{np.percentile(values[finite], 5):.3g} to {np.percentile(values[finite], 95):.3g}")


def _max_strain_rate(d):
    v = face_values(d["run"], "strain_rate_norm").max()
    return v, f"max ||D|| = {v:.1f} 1/s (cell means, all stored states)"


def _front_pressure(d):
    snap = state(d["run"], 0.3)
    near = snap["x"] > snap["x"].max() - 0.05
    v = largest(snap["node"]["pressure"][near])
    return v, f"max p within 5 cm of the front at t = {snap['time']:.2f} s: {v:.0f} Pa"


def _max_inertial(d):
    # I = ||D|| d / sqrt(p / rho_s) is infinite where p = 0 (the paper: "not well defined" at the
    # free surface): the largest finite value over the flowing cells
    snap = state(d["run"], 0.3)
    values = snap["face"]["inertial_number"][flowing(snap)]
    v = largest(values[np.isfinite(values)])
    return v, f"max I over the flowing cells with p > 0 at t = {snap['time']:.2f} s: {v:.3f}"


def _mu_median(d):
    snap = state(d["run"], 0.3)
    values = snap["face"]["friction_coefficient"][flowing(snap)]
    v = float(np.median(values)) if values.size else float("nan")
    return v, f"median mu(I) over the flowing cells at t = {snap['time']:.2f} s: {v:.3f}"


def _mu_front(d):
    snap = state(d["run"], 0.3)
    cx = snap["x"][snap["triangles"]].mean(axis=1)
    near = flowing(snap) & (cx > snap["x"].max() - 0.02)
    v = largest(snap["face"]["friction_coefficient"][near])
    return v, f"max mu(I) in flowing cells within 2 cm of the front at t = {snap['time']:.2f} s: {v:.3f}"


def _thickness_ratio(d):
    a = flowing_thickness(d["theta16"], (0.15, 0.23, 0.3, 0.4))
    b = flowing_thickness(d["theta0"], (0.12, 0.18, 0.22, 0.3))
    return a / max(b, 1e-12), (f"thickest layer with |u| > {FLOWING_SPEED:g} m/s: {a:.3f} m at 16 deg, "
                               f"{b:.3f} m at 0 deg (ratio {a / max(b, 1e-12):.2f})")


def _viscosity_behind_front(d):
    snap = state(d["run"], 0.56)
    cx = snap["x"][snap["triangles"]].mean(axis=1)
    near = flowing(snap) & (cx > snap["x"].max() - 0.10)
    v = np.median(snap["face"]["viscosity"][near]) if near.any() else float("nan")
    return v, f"median eta of the flowing cells within 10 cm of the front at t = {snap['time']:.2f} s: {v:.3f} Pa s"


def _gate_influence(d):
    lead0 = front_lead({"other": d["nogate0"], "reference": d["gate0"]}, 0.1)[0]
    lead16 = front_lead({"other": d["nogate16"], "reference": d["gate16"]}, 0.1)[0]
    return lead16 - lead0, f"front lead of the no-gate run at t = 0.1 s: {lead0 * 100:.2f} cm at 0 deg, " \
                           f"{lead16 * 100:.2f} cm at 16 deg"


def _adherence_height(d):
    v = relative(metric(d["other"], "final_height"), metric(d["reference"], "final_height"))
    return v, f"h_f = {metric(d['other'], 'final_height'):.4f} m against {metric(d['reference'], 'final_height'):.4f}" \
              f" m: {percent(v)}"


def _between(d):
    r = {k: metric(d[k], "runout") for k in ("adherence", "high", "friction")}
    ok = r["adherence"] <= r["high"] <= r["friction"]
    return ok, (f"r_f: adherence {r['adherence']:.4f} m, mu_b = 4.8 {r['high']:.4f} m, mu_b = 0.48 "
                f"{r['friction']:.4f} m")


def _uy(d, which):
    values = np.concatenate([s["node"]["velocity_y"] for s in snapshot_meshes(d["run"])])
    v = values.min() if which == "min" else values.max()
    return v, f"{which} u_y over the stored states: {v:+.3f} m/s"


def _basal_sliding(d):
    snap = state(d["run"], 0.22)
    on_bed = snap["y"] <= 1e-9
    x = snap["x"][on_bed]
    k = np.argmin(np.abs(x - 0.30))
    v = snap["node"]["velocity_x"][on_bed][k]
    return v, f"u_x at the bed node nearest x = 0.30 m (x = {x[k]:.3f} m) at t = {snap['time']:.2f} s: {v:.3f} m/s"


def _deep_start(d):
    snap = state(d["run"], 0.06)
    k = np.argmax(snap["node"]["velocity_x"])
    s = scenario_of(d["run"])
    return snap["y"][k] / s.h0, f"max u_x at t = {snap['time']:.2f} s is at y = {snap['y'][k]:.3f} m " \
                                f"({snap['y'][k] / s.h0:.2f} h0)"


def _mass(d):
    worst = max(metric(ds, "max_mass_deviation") for ds in d.values())
    name = max(d, key=lambda k: metric(d[k], "max_mass_deviation"))
    return worst, f"largest |A(t)/A(0) - 1| over {len(d)} runs: {percent(worst, 3, signed=False)} ({name})"


def _estimate(_):
    p, D = 2500 * 9.81 * 0.07, 17.0
    v = float(constitutive.mu_i_viscosity(np.array([D]), np.array([p]), TABLE1["mu_s"], TABLE1["mu_2"],
                                          TABLE1["I0"], TABLE1["k"], TABLE1["eta_min"])[0])
    return v, f"eq. (14) with p = {p:.0f} Pa, ||D|| = {D:g} 1/s: eta = {v:.2f} Pa s"


def _ratio_claim(key, section, statement, other, lo, hi, reference=None, departure=""):
    return Claim(key, section, statement, {"reference": reference or {}, "other": other}, runout_ratio,
                 lambda v: lo <= v <= hi, f"r_f ratio - 1 in [{percent(lo)}, {percent(hi)}]", departure)


CLAIMS = [
    Claim("equilibrium_time", "3.1", "mu(I), theta = 0: the mass reaches equilibrium at t_f = 1.02 s",
          {"run": {}}, _equilibrium, lambda v: abs(v - 1.02) <= 0.15, "at rest within 1.02 +- 0.15 s",
          departure=("Our column comes to rest earlier than the paper's. The paper's scheme (multipliers at the "
                     "vertices, stopping on relative increments) does not hold a resting layer at rest: in "
                     "tests/alg/test_rest.py a 2 cm layer creeps at 3.6e-2 m/s after 300 steps with the vertex "
                     "multipliers and stays below 1e-8 m/s with ours, and a creeping deposit reaches equilibrium "
                     "later. That this is the paper's 1.02 s is our reading, not a measurement of the paper's code.")),
    Claim("slow_at_076", "3.1", "mu(I), theta = 0: max |u| < 0.03 m/s at t = 0.76 s",
          {"run": {}}, _speed_076, lambda v: v < 0.03, "max |u| < 0.03 m/s",
          departure=("Not explained by a measurement yet: the front has stopped by then (t_f, claim 1); the speed is "
                     "that of the mass settling behind it.")),
    Claim("height_loss", "3.1", "mu(I), theta = 0: the final maximum thickness h_f is about 10 % smaller than in the "
          "experiments (where the thickness at the wall stays h0)", {"run": {}}, _height_loss,
          lambda v: -0.15 <= v <= -0.05, "h_f / h0 - 1 in [-15 %, -5 %]",
          departure=("h_f is the height at the upper wall, where the column's corner stays at rest with the "
                     "stable-rest numerics (docs/numerics.md: Rest and the thin front); the paper's 10 % loss is "
                     "that of its simulations, which creep (claim 1), not of the experiments, where the wall "
                     "thickness stays h0.")),
    Claim("viscosity_range", "3.1", "mu(I): the viscosity varies from 0.1 Pa s (the floor) at the free surface to "
          "about 1.5 Pa s at the base", {"run": {}}, _viscosity_range,
          lambda v: v[0] <= 0.11 and 1.0 <= v[1] <= 2.25, "min <= 0.11 Pa s and max in [1.0, 2.25] Pa s"),
    Claim("viscosity_flowing_03", "3.1", "mu(I): within the flowing layer at t = 0.3 s, 0.1 < eta < 0.7 Pa s",
          {"run": {}}, lambda d: _flowing_fraction_within(d, "viscosity", 0.09, 0.77, 0.3), lambda v: v >= 0.9,
          ">= 90 % of the flowing cells in [0.09, 0.77] Pa s"),
    Claim("strain_rate_max", "3.1", "mu(I): the maximum strain rate is around 70 1/s (near the front and the base)",
          {"run": {}}, _max_strain_rate, lambda v: 35 <= v <= 140, "in [35, 140] 1/s"),
    Claim("front_pressure", "3.1", "mu(I): the pressure is already about 200 Pa near the front",
          {"run": {}}, _front_pressure, lambda v: 100 <= v <= 400, "in [100, 400] Pa"),
    Claim("viscosity_estimate", "3.1", "Order of magnitude from eq. (14) with p = rho_s g h0/2 = 1716 Pa and "
          "||D|| = 17 1/s: eta = 1.2 Pa s", {}, _estimate, lambda v: 1.0 <= v <= 1.4, "in [1.0, 1.4] Pa s"),
    Claim("inertial_number_small", "3.1", "mu(I): I is below 0.1 in most of the flowing region",
          {"run": {}}, lambda d: _flowing_fraction_within(d, "inertial_number", 0.0, 0.1, 0.3), lambda v: v > 0.5,
          "> 50 % of the flowing cells at t = 0.3 s"),
    Claim("inertial_number_front", "3.1", "mu(I): near the front and the free surface I reaches about 0.8",
          {"run": {}}, _max_inertial, lambda v: 0.4 <= v <= 1.6, "max in [0.4, 1.6]"),
    Claim("friction_flowing", "3.1", "mu(I): within most of the flowing region 0.5 < mu(I) < 0.54",
          {"run": {}}, _mu_median, lambda v: 0.49 <= v <= 0.55, "median in [0.49, 0.55]"),
    Claim("friction_front", "3.1", "mu(I): mu(I) exceeds 0.6 at the very front",
          {"run": {}}, _mu_front, lambda v: v > 0.6, "max within 2 cm of the front > 0.6"),
    _ratio_claim("eta1_runout", "3.1", "eta = 1 Pa s: the final runout is 5 % smaller than with mu(I)", ETA1,
                 -0.10, 0.0,
          departure=("A property of the model as discretised, not of convergence: the difference is the same with the"
                     " paper's stopping on increments and under mesh refinement (docs/measurements.md: mu(I) against"
                     " eta = 1).")),
    _ratio_claim("eta0p1_runout", "3.1", "eta = 0.1 Pa s: the final runout is about 5 % larger than with mu(I)",
                 dict(law="constant", eta=0.1), 0.0, 0.10),
    Claim("eta10_different", "3.1", "eta = 10 Pa s: viscous effects strongly change the flow",
          {"reference": {}, "other": dict(law="constant", eta=10.0)}, runout_ratio, lambda v: abs(v) >= 0.15,
          "|r_f ratio - 1| >= 15 %"),
    Claim("eta1_runout_theta16", "3.2", "theta = 16 deg: with eta = 1 Pa s the runout is smaller than with mu(I)",
          {"reference": {"theta": 16.0}, "other": dict(ETA1, theta=16.0)}, runout_ratio, lambda v: v < 0,
          "r_f ratio - 1 < 0"),
    Claim("flowing_thickness", "3.2", "The maximum flowing thickness is about 0.1 m at theta = 16 deg and about "
          "0.05 m at theta = 0", {"theta16": {"theta": 16.0}, "theta0": {}}, _thickness_ratio,
          lambda v: 1.4 <= v <= 2.8, "ratio 16 deg / 0 deg in [1.4, 2.8]"),
    Claim("viscosity_flowing_theta16", "3.2", "theta = 16 deg: within the flowing region 0.1 < eta < 0.7 Pa s",
          {"run": {"theta": 16.0}}, lambda d: _flowing_fraction_within(d, "viscosity", 0.09, 0.77, 0.3),
          lambda v: v >= 0.9, ">= 90 % of the flowing cells at t = 0.3 s in [0.09, 0.77] Pa s"),
    Claim("viscosity_front_theta16", "3.2", "theta = 16 deg, t = 0.56 s: eta < 0.3 Pa s over the 10 cm behind the "
          "front", {"run": {"theta": 16.0}}, _viscosity_behind_front, lambda v: v < 0.3, "median < 0.3 Pa s"),
    Claim("gate_same_deposit_theta0", "4.1", "theta = 0: the deposits with and without the gate are almost the same",
          {"reference": ETA1, "other": dict(ETA1, gate=False)}, deposit_difference, lambda v: v <= 0.05,
          "|r_f| and |h_f| differences <= 5 %"),
    Claim("gate_same_deposit_theta16", "4.1", "theta = 16 deg: the same deposit with and without the gate",
          {"reference": dict(ETA1, theta=16.0), "other": dict(ETA1, theta=16.0, gate=False)}, deposit_difference,
          lambda v: v <= 0.05, "|r_f| and |h_f| differences <= 5 %"),
    Claim("gate_slows_front", "4.1", "With the gate the front advances less rapidly than without",
          {"reference": ETA1, "other": dict(ETA1, gate=False)}, lambda d: front_lead(d, 0.1), lambda v: v > 0,
          "x_f without gate > x_f with gate at t = 0.1 s"),
    Claim("gate_more_at_16", "4.1", "The influence of the gate is even higher at theta = 16 deg than at theta = 0",
          {"gate0": ETA1, "nogate0": dict(ETA1, gate=False), "gate16": dict(ETA1, theta=16.0),
           "nogate16": dict(ETA1, theta=16.0, gate=False)}, _gate_influence, lambda v: v > 0,
          "front lead at 16 deg > at 0 deg"),
    Claim("wall_friction", "4.2", "mu_w = tan 25.5 deg instead of tan 10.5 deg has very little influence",
          {"reference": ETA1, "other": dict(ETA1, mu_w=0.477)}, deposit_difference, lambda v: v <= 0.03,
          "|r_f| and |h_f| differences <= 3 %"),
    Claim("adherence_height", "4.2", "Adherence at the bed (no gate): h_f about 4 % higher than with mu_b = 0.48",
          {"reference": dict(ETA1, gate=False), "other": dict(ETA1, gate=False, bed="adherence")},
          _adherence_height, lambda v: 0.01 <= v <= 0.08, "h_f ratio - 1 in [+1 %, +8 %]",
          departure=("As claim 3: h_f is the height at the upper wall, which stays h0 in both runs with the "
                     "stable-rest numerics.")),
    _ratio_claim("adherence_runout", "4.2", "Adherence at the bed (no gate): the runout is reduced by 10 %",
                 dict(ETA1, gate=False, bed="adherence"), -0.15, -0.05, reference=dict(ETA1, gate=False),
          departure=("Fronts on a no-slip bed stop short in this model: against contact dynamics the front stops "
                     "short by more than the tolerance of the validation, converged in mesh, tolerance and time step "
                     "(the validation section; docs/validation.md: Fronts on a no-slip bed). A larger shortening by "
                     "adherence is consistent with that.")),
    Claim("high_friction_between", "4.2", "mu_b = 4.8: runout in between adherence and mu_b = 0.48",
          {"adherence": dict(ETA1, gate=False, bed="adherence"), "high": dict(ETA1, mu_b=4.8), "friction": ETA1},
          _between, lambda v: bool(v), "r_f(adherence) <= r_f(4.8) <= r_f(0.48)",
          departure=("The claim compares the adherence run without the gate with the mu_b = 4.8 run with the gate: "
                     "the gate alone shortens the eta = 1 runout by more than these two runs differ (claim "
                     "gate_same_deposit_theta0 gives its size).")),
    Claim("basal_sliding", "5.1", "eta = 1: the mass slips at the bed near the front (e.g. t = 0.22 s, x = 30 cm)",
          {"run": ETA1}, _basal_sliding, lambda v: v > 0.01, "u_x at the bed > 0.01 m/s"),
    Claim("deep_start", "5.1", "eta = 1, t = 0.06 s: the maximum horizontal velocity is at depth, close to the bottom",
          {"run": ETA1}, _deep_start, lambda v: v < 0.33, "at y < h0 / 3"),
    Claim("uy_down", "5.1", "eta = 1: the maximum downward vertical velocity is about 0.6 m/s",
          {"run": ETA1}, lambda d: _uy(d, "min"), lambda v: -0.9 <= v <= -0.4, "min u_y in [-0.9, -0.4] m/s"),
    Claim("uy_up", "5.1", "eta = 1: the maximum upward vertical velocity is about 0.06 m/s",
          {"run": ETA1}, lambda d: _uy(d, "max"), lambda v: 0.03 <= v <= 0.12, "max u_y in [0.03, 0.12] m/s",
          departure=("Not explained by a measurement yet: the value is the largest over the stored states (the "
                     "snapshot times) only; whether a larger upward speed occurs between them is not measured.")),
]

#: The mass-balance claim covers every run of the config.
MASS_CLAIM = Claim("mass_loss", "3", "The mass loss during the simulations is smaller than 0.8 %", {}, _mass,
                   lambda v: v < 0.008, "max |A(t)/A(0) - 1| < 0.8 % in every run")


def evaluate(claim: Claim, datasets) -> Tuple[str, str]:
    """``(verdict, our value in words)``; verdict is ``pass`` or ``fail``."""
    value, text = claim.measure(datasets)
    return ("pass" if claim.passes(value) else "fail"), text

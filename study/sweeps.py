"""Sweeps of numerical settings: cases x sweeps of levels over a base, each run named after its settings, and
the Richardson estimate of a sequence of levels (the study parts speed_vs_error and mesh_ladders).

A section names cases (scenario entries), settings shared by every run
(``base``) and sweeps: each an ordered list of levels, coarse to fine, that
override the base, or ``{cases: [...], levels: [...]}`` for some cases only;
a level may be ``{cases: [...], settings: {...}}``, run for those of the
sweep's cases only (a finer level that only some cases can afford).
A run is one case with the base and one level; runs with the same settings
are one run, named after its settings (:func:`run_name`).
"""
from __future__ import annotations

import math

from solver.collapse.config import scenario_from_entries
from solver.errors import ParameterError


def _label(value, unit_scale, unit):
    return f"{value * unit_scale:g}".replace(".", "p") + unit


#: Settings named in a run's name when they differ from the :class:`~solver.collapse.scenario.Scenario` defaults
#: (mesh size, time step and minimum iterations are always named).
NAMED_SETTINGS = {"residual_tol": "tol", "increment_tol": "itol", "max_iterations": "max", "r": "r",
                  "pressure_relaxation": "omega", "accelerator": "", "numerics": "", "remesh_every": "remesh",
                  "remesh_quality": "quality", "size_speed": "usize", "dt_control": "", "courant": "C",
                  "dt_max": "dtmax"}


def run_name(case, scenario):
    """Name of a run from its case and its numerical settings (identical settings, identical name)."""
    defaults = scenario.defaults()
    name = (f"{case}_h{_label(scenario.h_min, 1e3, 'mm')}-{_label(scenario.h_max, 1e3, 'mm')}"
            f"_dt{_label(scenario.dt, 1e3, 'ms')}_it{scenario.min_iterations}")
    for key, short in NAMED_SETTINGS.items():
        value = getattr(scenario, key)
        if value != defaults[key]:
            name += f"_{short}{value:g}" if isinstance(value, (int, float)) else f"_{short}{value}"
    return name.replace(".", "p")


def sweep_levels_and_cases(section, sweep, source):
    """``(levels, cases)`` of a sweep of a section: a sweep is a non-empty list of levels (settings), run for
    every case, or ``{cases: [names], levels: [...]}``, run for those cases only."""
    spec = section["sweeps"][sweep]
    cases = list(section["cases"])
    if isinstance(spec, dict) and set(spec) == {"cases", "levels"}:
        spec, cases = spec["levels"], spec["cases"]
        if not isinstance(cases, list) or not cases or any(case not in section["cases"] for case in cases):
            raise ParameterError(f"{source}: sweeps: {sweep}: cases", cases,
                                 f"must be a non-empty list of the section's cases {list(section['cases'])}")
    if not isinstance(spec, list) or not spec:
        raise ParameterError(f"{source}: sweeps: {sweep}", spec, "must be a non-empty list of settings, or a mapping "
                                                                  "with cases and levels")
    return spec, cases


def restricted(level):
    """Whether a level of a sweep is ``{cases: [names], settings: {...}}`` (run for those cases only)."""
    return isinstance(level, dict) and set(level) == {"cases", "settings"}


def level_settings_and_cases(sweep, index, level, cases, source):
    """``(settings, cases)`` of one level of a sweep run for ``cases``: a level is its settings, or
    ``{cases: [names], settings: {...}}``, run for those of ``cases`` only."""
    if restricted(level):
        only = level["cases"]
        if not isinstance(only, list) or not only or any(case not in cases for case in only):
            raise ParameterError(f"{source}: sweeps: {sweep}[{index}]: cases", only,
                                 f"must be a non-empty list of the sweep's cases {cases}")
        return level["settings"], only
    return level, cases


def sweep_runs(section, source="config: speed_vs_error", anchor="reference"):
    """``(runs, membership)``: ``{run name: Scenario}`` and ``{run name: [(case, sweep, level index)]}``.

    ``anchor``: the key naming the sweep the study is anchored on (``reference``: one sweep), or the sweeps
    (a list: the mesh ladders' ``ladder``)."""
    if not isinstance(section, dict):
        raise ParameterError(source, section, "must be a mapping with cases, base and sweeps")
    for key in ("cases", "sweeps", anchor):
        if key not in section:
            raise ParameterError(f"{source}: {key}", None, "is required")
    cases, sweeps, base = section["cases"], section["sweeps"], section.get("base") or {}
    anchored = section[anchor] if isinstance(section[anchor], list) else [section[anchor]]
    if not anchored or any(name not in sweeps for name in anchored):
        raise ParameterError(f"{source}: {anchor}", section[anchor], f"must be one of the sweeps {list(sweeps)}"
                             + (" (or a list of them)" if anchor != "reference" else ""))
    specs = {sweep: sweep_levels_and_cases(section, sweep, source) for sweep in sweeps}
    # the states every run stores (a section may set them: the ladders' maps of the dissipation); none else
    snapshot_times = list(section.get("snapshot_times") or [])
    runs, membership = {}, {}
    for case, entries in cases.items():
        for sweep, (levels, sweep_cases) in specs.items():
            if case not in sweep_cases:
                continue
            for index, level in enumerate(levels):
                level, level_cases = level_settings_and_cases(sweep, index, level, sweep_cases, source)
                if case not in level_cases:
                    continue
                settings = {**(entries or {}), **base, **level, "snapshot_times": snapshot_times}
                scenario = scenario_from_entries(source, f"{case}/{sweep}[{index}]", settings)
                name = run_name(case, scenario)
                scenario = scenario.replace(name=name)
                if name in runs and runs[name] != scenario:
                    raise ParameterError(f"{source}: sweeps: {sweep}[{index}]", level,
                                         f"gives run '{name}' with settings different from another run of that "
                                         "name: a setting that is swept must be in study.sweeps.NAMED_SETTINGS")
                runs[name] = scenario
                membership.setdefault(name, []).append((case, sweep, index))
    return runs, membership


def sweep_levels(membership):
    """``{(case, sweep): [run names, coarse to fine]}``."""
    out = {}
    for name, roles in membership.items():
        for case, sweep, index in roles:
            out.setdefault((case, sweep), []).append((index, name))
    return {key: [name for _, name in sorted(levels)] for key, levels in out.items()}


def common_ratio(values, levels=3):
    """The ratio q > 1 by which every level divides the last one's value (``values`` coarse to fine, at least
    ``levels`` of them: a ladder), or None."""
    ratios = [coarse / fine for coarse, fine in zip(values, values[1:])]
    if len(values) < levels or min(ratios) <= 1.0 or not math.isclose(min(ratios), max(ratios), rel_tol=1e-6):
        return None
    return ratios[0]


def richardson(values, ratio):
    """``(observed order, extrapolated value, error estimate of the last value)`` from three levels.

    Without a monotone sequence the order is undefined (nan) and the
    estimate falls back to the last difference ``|f3 - f2|``.
    """
    f1, f2, f3 = values[-3:]
    d1, d2 = f2 - f1, f3 - f2
    if d1 * d2 <= 0 or d2 == 0 or abs(d2) >= abs(d1):
        return float("nan"), float(f3), abs(d2)
    order = math.log(abs(d1) / abs(d2)) / math.log(ratio)
    extrapolated = f3 + d2 / (ratio ** order - 1.0)
    return order, extrapolated, abs(extrapolated - f3)

"""The state of a collapse run between two time steps, and its checkpoint file.

A run is its scenario, the state between two steps of eqs. (26)-(30)
(:class:`RunState`: time, step count, what it has recorded and counted so
far) and its material domain (:class:`~solver.collapse.domain.SavedDomain`:
the mesh, the problem and its fields).  :class:`Checkpointer` writes both
every ``interval`` seconds of wall time, atomically
(:func:`solver.atomic.atomic_output`), and reads them back: what it stores
are the fields of these two dataclasses, so a field added to the state is
checkpointed with it.  A run continued from its checkpoint goes on step for
step as the uninterrupted run.

The file is an uncompressed ``npz`` archive of numbers and JSON
(:mod:`solver.arraytree`): reading one cannot run code, unlike the pickle
files of versions up to 4, which are refused without being unpickled.  A
checkpoint comes from outside the run, so everything in it is checked
before it is used (:func:`check_saved_run`): its format version, the
scenario (its settings and their SHA-256), the time within [0, t_max) on
the grid of dt, the counts, the series' lengths, finite values, and the
arrays' shapes against the mesh they are for.  Whatever fails raises
:class:`CheckpointError` naming the file and the reason, in one line.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Dict, List, NamedTuple, Optional

import numpy as np

from solver import arraytree
from solver.atomic import atomic_output
from solver.collapse.diagnostics import Snapshot
from solver.collapse.domain import SavedDomain
from solver.collapse.recovery import no_events
from solver.errors import ParameterError
from solver.fields import TIME_SERIES
from solver.mesh.tags import BED, FREE_SURFACE, GATE, WALL

#: Format of the checkpoint files (7: the run event remesh_surface_change counted; 6: no solved multipliers, the
#: extrapolated warm start removed, and the
#: scenario keys residual_tol and increment_tol for tol; 5: an npz archive of arrays and JSON, with the
#: scenario's SHA-256; 4 and
#: before were pickles: 4 the optimality residuals in the series and the viscosity of the local augmentation;
#: 3 the fields of RunState and SavedDomain; 2 a list of attributes).
CHECKPOINT_VERSION = 7
#: What the file says it is (so that another npz archive is not taken for a checkpoint).
CHECKPOINT_FORMAT = "granular-collapse checkpoint"


class CheckpointError(ParameterError):
    """A checkpoint file cannot continue this run (unreadable, another version, another scenario, inconsistent).

    ``key`` names the file (and the part of it); without a ``value`` the message is "key: rule".
    """

    def __init__(self, key, value, rule):
        super().__init__(key, value, rule)
        if value is None:
            self.args = (f"{key}: {rule}",)


@dataclass
class RunState:
    """Everything a run has done before its next step (the domain apart)."""

    step_dt: float                      # s, dt of the last (sub)step solved
    pending_snapshots: List[float]      # s, snapshot times not reached yet
    t: float = 0.0                      # s, time of the current state
    k: int = 0                          # steps taken
    step_multiple: int = 1              # the last step was step_multiple x the scenario's dt
    series: Dict[str, list] = field(default_factory=lambda: {name: [] for name in TIME_SERIES})
    snapshots: List[Snapshot] = field(default_factory=list)
    final_snapshot: Optional[Snapshot] = None   # the state of the last step, before its move
    remesh_count: int = 0
    total_iterations: int = 0           # nonlinear iterations of the step solver, failed attempts included
    events: Dict[str, float] = field(default_factory=no_events)   # RUN_EVENTS name -> count
    flow_started: bool = False          # max |u| has exceeded 10 rest_speed
    linear_algebra: Dict[str, float] = field(default_factory=dict)   # costs of the problems destroyed
    area0: float = float("nan")         # m2, of the initial domain
    potential_energy0: float = float("nan")   # J/m, of the initial domain

    @classmethod
    def start(cls, scenario):
        """The state of a run of ``scenario`` before its first step."""
        return cls(step_dt=scenario.dt, pending_snapshots=list(scenario.snapshot_times))


def _fields(instance):
    return {f.name: getattr(instance, f.name) for f in dataclasses.fields(instance)}


class SavedRun(NamedTuple):
    """A run read from its checkpoint."""

    state: RunState
    domain: SavedDomain
    elapsed: float                      # s of wall time the run had taken


class Checkpointer:
    """Writes a run's checkpoint to ``path`` when ``interval`` seconds of wall time have passed since the
    last one (no ``path``: never)."""

    def __init__(self, path, interval):
        self.path, self.interval = path, interval
        self.last_written = time.perf_counter()

    def due(self):
        return bool(self.path) and time.perf_counter() - self.last_written >= self.interval

    def write(self, path, scenario, state: RunState, domain: Optional[SavedDomain], elapsed):
        """Write the run to ``path`` (npz; atomically, via ``path.part``); False without a saved domain."""
        if domain is None:
            return False
        data = dict(format=CHECKPOINT_FORMAT, version=CHECKPOINT_VERSION, scenario=scenario.as_dict(),
                    scenario_sha256=scenario_hash(scenario), elapsed=elapsed,
                    state=_fields(state), domain=_fields(domain))
        with atomic_output(path) as partial, open(partial, "wb") as fh:
            arraytree.write(fh, data, classes=(Snapshot,))
            fh.flush()
            os.fsync(fh.fileno())
        self.last_written = time.perf_counter()
        return True

    @staticmethod
    def read(path, scenario) -> SavedRun:
        """The run saved in ``path``, checked against ``scenario`` (:func:`check_saved_run`);
        :class:`CheckpointError` if the file is unreadable, not a checkpoint, of another format version, of a
        scenario with other settings, or inconsistent."""
        try:
            data = arraytree.read(path, classes=(Snapshot,))
        except OSError as err:
            raise CheckpointError(path, None, f"not a readable checkpoint ({err.strerror or err})") from None
        except arraytree.TreeError as err:
            raise CheckpointError(path, None, f"not a readable checkpoint: {err}") from None
        return check_saved_run(path, data, scenario)


def scenario_hash(scenario):
    """SHA-256 of the scenario's settings (its :meth:`~Scenario.as_dict`, as canonical JSON)."""
    text = json.dumps(scenario.as_dict(), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def check_saved_run(path, data, scenario) -> SavedRun:
    """The :class:`SavedRun` of a checkpoint's tree ``data`` once it is shown to continue ``scenario``.

    Checked: the format and version, the scenario's settings and hash,
    the fields of the state and the domain, t in [0, t_max) and on the grid
    of dt, k and the counts non-negative integers, the series of equal
    lengths, every float of the state and the domain finite but where a
    series records NaN, and the mesh's arrays consistent (node indices in
    range, one position per node).  The problem's arrays are checked
    against the rebuilt problem by :func:`check_same_shapes`.
    """
    def refuse(value, rule):
        raise CheckpointError(path, value, rule)

    if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT:
        refuse(None, f"not a checkpoint (an npz archive without format = {CHECKPOINT_FORMAT!r})")
    if data.get("version") != CHECKPOINT_VERSION:
        refuse(data.get("version"), f"checkpoint format version must be {CHECKPOINT_VERSION}")
    saved, expected = data.get("scenario"), scenario.as_dict()
    if not isinstance(saved, dict) or saved != expected:
        saved = saved if isinstance(saved, dict) else {}
        changed = sorted(k for k in set(saved) | set(expected) if saved.get(k) != expected.get(k))
        refuse(changed, "the checkpoint is of a scenario with other settings")
    if data.get("scenario_sha256") != scenario_hash(scenario):
        refuse(data.get("scenario_sha256"), "the scenario's SHA-256 does not match its settings")
    state = _dataclass(path, RunState, data.get("state"), "state")
    domain = _dataclass(path, SavedDomain, data.get("domain"), "domain")
    elapsed = data.get("elapsed")
    if not (_is_float(elapsed) and elapsed >= 0):
        refuse(elapsed, "elapsed must be a finite number of seconds >= 0")
    _check_state(path, state, scenario)
    _check_domain(path, domain)
    return SavedRun(state, domain, float(elapsed))


def check_same_shapes(path, saved, live, where="problem_state", optional=()):
    """``saved`` (a checkpoint's nested dicts, lists and arrays) has the structure and array shapes of ``live``
    (the same of the rebuilt domain, every optional part present; a saved list may be shorter, and a saved
    entry whose key is in ``optional`` None); :class:`CheckpointError` naming the first part that differs."""
    def refuse(value, rule):
        raise CheckpointError(f"{path}: {where}", _Brief(value), rule)

    if isinstance(live, dict):
        if not isinstance(saved, dict) or set(saved) != set(live):
            refuse(sorted(map(str, saved)) if isinstance(saved, dict) else saved,
                   f"must have the rebuilt problem's keys {sorted(map(str, live))}")
        for key in live:
            if not (key in optional and saved[key] is None):
                check_same_shapes(path, saved[key], live[key], f"{where}.{key}", optional)
    elif isinstance(live, list):        # a list may be shorter (the multipliers of the last solves)
        if not isinstance(saved, list) or len(saved) > len(live):
            refuse(saved, f"must be a list of at most {len(live)} items as the rebuilt problem's")
        for i, (a, b) in enumerate(zip(saved, live)):
            check_same_shapes(path, a, b, f"{where}[{i}]", optional)
    elif isinstance(live, tuple):
        if not isinstance(saved, tuple) or len(saved) != len(live):
            refuse(saved, f"must hold {len(live)} items as the rebuilt problem's")
        for i, (a, b) in enumerate(zip(saved, live)):
            check_same_shapes(path, a, b, f"{where}[{i}]", optional)
    elif isinstance(live, np.ndarray):
        if not isinstance(saved, np.ndarray) or saved.shape != live.shape or saved.dtype.kind != live.dtype.kind:
            refuse(saved, f"must be an array of shape {live.shape} ({live.dtype}) as the rebuilt problem's: "
                          "the checkpoint is for another mesh")
        if live.dtype.kind == "f" and not np.all(np.isfinite(saved)):
            refuse(saved, "must be finite (it has NaN or infinite values)")
    elif live is None and saved is not None:
        refuse(saved, "must be None as the rebuilt problem's")


class _Brief:
    """A value shown in a message by a shortened repr (so that the rule after it is never lost to its length)."""

    def __init__(self, value):
        self.value = value

    def __repr__(self):
        return _brief(self.value)


def _brief(value, depth=0):
    if isinstance(value, np.ndarray):
        return f"<array of shape {value.shape}, {value.dtype}>"
    if isinstance(value, dict):
        items = [f"{k!r}: {_brief(v, depth + 1)}" for k, v in list(value.items())[:4]]
        return "{" + ", ".join(items) + (", ..." if len(value) > 4 else "") + "}" if depth < 2 else "{...}"
    if isinstance(value, (list, tuple)):
        items = [_brief(v, depth + 1) for v in value[:4]]
        return "[" + ", ".join(items) + (f", ... ({len(value)} items)" if len(value) > 4 else "") + "]"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_float(value):
    return isinstance(value, (int, float, np.number)) and not isinstance(value, bool) and math.isfinite(value)


def _is_count(value):
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 0


def _dataclass(path, cls, fields_, key):
    names = {f.name for f in dataclasses.fields(cls)}
    if not isinstance(fields_, dict) or set(fields_) != names:
        have = set(fields_) if isinstance(fields_, dict) else set()
        raise CheckpointError(f"{path}: {key}", None, f"must hold the fields of {cls.__name__}; missing "
                                                      f"{sorted(names - have)}, unknown {sorted(have - names)}")
    return cls(**fields_)


def _check_state(path, state: RunState, scenario):
    def require(condition, key, value, rule):
        if not condition:
            raise CheckpointError(f"{path}: state.{key}", _Brief(value), rule)

    require(_is_float(state.t) and 0 <= state.t < scenario.t_max, "t", state.t,
            f"the time must be in [0, t_max = {scenario.t_max}) s")
    require(abs(state.t / scenario.dt - round(state.t / scenario.dt)) < 1e-6, "t", state.t,
            f"the time must be on the grid of dt = {scenario.dt} s")
    for key in ("k", "step_multiple", "remesh_count", "total_iterations"):
        require(_is_count(getattr(state, key)), key, getattr(state, key), "must be an integer >= 0")
    require(_is_float(state.step_dt) and state.step_dt > 0, "step_dt", state.step_dt, "must be a number > 0")
    require(isinstance(state.flow_started, bool), "flow_started", state.flow_started, "must be true or false")
    require(isinstance(state.series, dict) and set(state.series) == set(TIME_SERIES), "series",
            sorted(state.series) if isinstance(state.series, dict) else state.series,
            "must hold the series of solver.fields.TIME_SERIES")
    lengths = {len(v) if isinstance(v, list) else -1 for v in state.series.values()}
    require(len(lengths) == 1 and min(lengths) >= 0, "series", sorted(lengths),
            "the series must be lists of equal lengths")
    for name, values in state.series.items():
        require(all(isinstance(v, (int, float, np.number, np.bool_)) for v in values), f"series.{name}",
                values, "must hold numbers")
    require(isinstance(state.events, dict) and set(state.events) == set(no_events())
            and all(_is_float(v) for v in state.events.values()), "events", state.events,
            "must count every event of solver.fields.RUN_EVENTS with finite numbers")
    require(isinstance(state.pending_snapshots, list) and all(_is_float(t) for t in state.pending_snapshots),
            "pending_snapshots", state.pending_snapshots, "must be a list of times")
    require(isinstance(state.linear_algebra, dict) and all(_is_float(v) for v in state.linear_algebra.values()),
            "linear_algebra", state.linear_algebra, "must map costs to finite numbers")
    for snapshot in state.snapshots + ([state.final_snapshot] if state.final_snapshot is not None else []):
        require(isinstance(snapshot, Snapshot), "snapshots", type(snapshot).__name__, "must hold Snapshots")
        _check_snapshot(path, snapshot)


def _check_snapshot(path, s: Snapshot):
    n, m = len(s.vertices), len(s.triangles)
    ok = (s.vertices.shape == (n, 2) and s.triangles.shape == (m, 3) and s.triangles.dtype.kind in "iu"
          and (m == 0 or 0 <= s.triangles.min() <= s.triangles.max() < n)
          and all(np.shape(v) == (n,) for v in s.node_fields.values())
          and all(np.shape(v) == (m,) for v in s.cell_fields.values())
          and np.all(np.isfinite(s.vertices)))
    if not ok:
        raise CheckpointError(f"{path}: snapshot", _Brief(s.time), "its arrays do not fit its mesh")


def _check_domain(path, d: SavedDomain):
    def require(condition, key, rule):
        if not condition:
            value = getattr(d, key) if "." not in key else d.mesh_source.get(key.split(".")[1])
            raise CheckpointError(f"{path}: domain.{key}", _Brief(value), rule)

    source = d.mesh_source
    require(isinstance(source, dict) and set(source) == {"x", "cells", "facets", "facet_values"},
            "mesh_source", "must hold x, cells, facets and facet_values")
    x, cells, facets, values = (source[k] for k in ("x", "cells", "facets", "facet_values"))
    arrays = all(isinstance(a, np.ndarray) for a in (x, cells, facets, values))
    require(arrays and x.ndim == 2 and x.shape[1] == 2 and x.dtype.kind == "f" and np.all(np.isfinite(x)),
            "mesh_source.x", "must be finite (N, 2) node coordinates")
    n = len(x)
    for key, a, width in (("cells", cells, 3), ("facets", facets, 2)):
        require(a.ndim == 2 and a.shape[1] == width and a.dtype.kind in "iu" and len(a) > 0
                and 0 <= a.min() and a.max() < n, f"mesh_source.{key}", f"must be (., {width}) node indices < {n}")
    require(values.shape == (len(facets),) and set(np.unique(values).tolist()) <= {BED, WALL, GATE, FREE_SURFACE},
            "mesh_source.facet_values", "must tag each facet BED, WALL, GATE or FREE_SURFACE")
    require(isinstance(d.positions, np.ndarray) and d.positions.shape == (n, 3) and d.positions.dtype.kind == "f"
            and np.all(np.isfinite(d.positions)), "positions", f"must be finite (N = {n}, 3) node positions")
    require(isinstance(d.material_coordinates, np.ndarray) and d.material_coordinates.dtype.kind == "f"
            and np.all(np.isfinite(d.material_coordinates)), "material_coordinates", "must be finite numbers")
    require(isinstance(d.gate_facets, np.ndarray) and d.gate_facets.dtype.kind in "iu", "gate_facets",
            "must be an integer array")
    require(_is_float(d.built_at) and d.built_at >= 0, "built_at", "must be a time >= 0")
    require(isinstance(d.operator_stale, bool), "operator_stale", "must be true or false")
    require(isinstance(d.problem_costs, dict) and all(_is_float(v) for v in d.problem_costs.values()),
            "problem_costs", "must map costs to finite numbers")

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

A checkpoint of another :data:`CHECKPOINT_VERSION` or of a scenario with
other settings is refused with :class:`CheckpointError`.
"""
from __future__ import annotations

import dataclasses
import os
import pickle
import time
from dataclasses import dataclass, field
from typing import Dict, List, NamedTuple, Optional

from solver.atomic import atomic_output
from solver.collapse.diagnostics import Snapshot
from solver.collapse.domain import SavedDomain
from solver.collapse.recovery import no_events
from solver.errors import ParameterError
from solver.fields import TIME_SERIES

#: Format of the checkpoint files (4: the optimality residuals in the series and the viscosity of the local
#: augmentation; 3: the fields of RunState and SavedDomain; 2 held a list of attributes).
CHECKPOINT_VERSION = 4


class CheckpointError(ParameterError):
    """A checkpoint file cannot continue this run (unreadable, another version, another scenario)."""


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
        """Write the run to ``path`` (pickle; atomically, via ``path.part``); False without a saved domain."""
        if domain is None:
            return False
        data = dict(version=CHECKPOINT_VERSION, scenario=scenario.as_dict(), elapsed=elapsed,
                    state=_fields(state), domain=_fields(domain))
        with atomic_output(path) as partial, open(partial, "wb") as fh:
            pickle.dump(data, fh, protocol=pickle.HIGHEST_PROTOCOL)
            fh.flush()
            os.fsync(fh.fileno())
        self.last_written = time.perf_counter()
        return True

    @staticmethod
    def read(path, scenario) -> SavedRun:
        """The run saved in ``path``; :class:`CheckpointError` if the file is unreadable, of another format
        version, or of a scenario with other settings."""
        try:
            with open(path, "rb") as fh:
                data = pickle.load(fh)
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ValueError) as err:
            raise CheckpointError(path, None, f"not a readable checkpoint ({type(err).__name__}: {err})") from None
        if not isinstance(data, dict) or data.get("version") != CHECKPOINT_VERSION:
            raise CheckpointError(path, data.get("version") if isinstance(data, dict) else None,
                                  f"checkpoint format version must be {CHECKPOINT_VERSION}")
        if data["scenario"] != scenario.as_dict():
            changed = sorted(k for k in set(data["scenario"]) | set(scenario.as_dict())
                             if data["scenario"].get(k) != scenario.as_dict().get(k))
            raise CheckpointError(path, changed, "the checkpoint is of a scenario with other settings")
        return SavedRun(RunState(**data["state"]), SavedDomain(**data["domain"]), data["elapsed"])

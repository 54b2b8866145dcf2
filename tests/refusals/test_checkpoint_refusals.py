"""Refusal corpus: checkpoints (solver/collapse/checkpoint.py, solver/arraytree.py).

A checkpoint comes from outside the run.  Each bad one here (a pickle that
would run a command, a damaged archive, a tree that lies about its time,
its counts, its series or its mesh) is refused by
``CollapseSimulation.from_checkpoint`` with a ``CheckpointError`` of one line
naming the file and the part at fault; ``resumable_simulation`` turns that
into one warning and a fresh start.  Nothing is unpickled, ever.
"""
import copy
import io
import json
import os
import pickle
import zipfile

import numpy as np
import pytest

from coarse_collapse import COARSE, simulate
from refusal_corpus import check_message, refused_call
from solver import arraytree
from solver.collapse.checkpoint import CHECKPOINT_VERSION
from solver.collapse.diagnostics import Snapshot
from solver.collapse.scenario import Scenario
from solver.collapse.simulation import CheckpointError, CollapseSimulation, resumable_simulation
from solver.io.archive import open_result

pytestmark = pytest.mark.verification

SCENARIO = Scenario(**COARSE)


@pytest.fixture(scope="module")
def valid_checkpoint(tmp_path_factory):
    """A checkpoint of the coarse run after 31 steps (past a remesh), and its tree."""
    path = str(tmp_path_factory.mktemp("checkpoint") / "run.ckpt")
    sim = CollapseSimulation(SCENARIO)
    for _ in range(31):
        sim.step()
    assert sim.write_checkpoint(path)
    return path, arraytree.read(path, classes=(Snapshot,))


class Payload:
    """What a crafted pickle would run on loading: it creates a file."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def write_tree(path, tree):
    with open(path, "wb") as fh:
        arraytree.write(fh, tree, classes=(Snapshot,))


def changed(tree, where, value):
    """A deep copy of ``tree`` with the item at the key path ``where`` (a tuple) set to ``value`` (or, if
    ``value`` is a callable, to ``value(old)``; ``DELETE`` removes it)."""
    tree = copy.deepcopy(tree)
    node = tree
    for key in where[:-1]:
        node = getattr(node, key) if isinstance(key, str) and isinstance(node, Snapshot) else node[key]
    if isinstance(node, Snapshot):
        setattr(node, where[-1], value(getattr(node, where[-1])))
    elif value is DELETE:
        del node[where[-1]]
    else:
        node[where[-1]] = value(node[where[-1]]) if callable(value) else value
    return tree


DELETE = object()
HALF = (lambda a: a[: len(a) // 2])
NAN_FIRST = (lambda a: np.where(np.arange(a.size).reshape(a.shape) == 0, np.nan, a))

#: (case, key path in the tree, new value, words the message must hold)
TREE_CASES = [
    ("no format", ("format",), "something else", ["not a checkpoint"]),
    ("old version", ("version",), 4, [f"version must be {CHECKPOINT_VERSION}"]),
    ("other settings", ("scenario", "dt"), 0.001, ["['dt']", "other settings"]),
    ("tampered hash", ("scenario_sha256",), "0" * 64, ["SHA-256"]),
    ("time past t_max", ("state", "t"), 5.0, ["state.t", "t_max"]),
    ("negative time", ("state", "t"), -0.002, ["state.t", "t_max"]),
    ("NaN time", ("state", "t"), float("nan"), ["state.t"]),
    ("time off the grid", ("state", "t"), 0.0613, ["state.t", "grid of dt"]),
    ("missing state", ("state",), DELETE, ["state", "missing"]),
    ("state without series", ("state", "series"), DELETE, ["state", "missing", "series"]),
    ("state with an extra field", ("state", "extra"), 1, ["state", "extra"]),
    ("negative k", ("state", "k"), -1, ["state.k", "integer >= 0"]),
    ("fractional k", ("state", "k"), 1.5, ["state.k", "integer >= 0"]),
    ("zero step", ("state", "step_dt"), 0.0, ["state.step_dt", "> 0"]),
    ("flow flag not a bool", ("state", "flow_started"), "yes", ["state.flow_started"]),
    ("a series cut short", ("state", "series", "time"), HALF, ["state.series", "equal lengths"]),
    ("a series of text", ("state", "series", "dt"), lambda v: ["x"] * len(v), ["state.series.dt", "numbers"]),
    ("a series missing", ("state", "series", "dt"), DELETE, ["state.series", "TIME_SERIES"]),
    ("an event missing", ("state", "events", "landings"), DELETE, ["state.events", "RUN_EVENTS"]),
    ("a NaN event", ("state", "events", "landing_area"), float("nan"), ["state.events"]),
    ("pending snapshots not times", ("state", "pending_snapshots"), ["soon"], ["state.pending_snapshots"]),
    ("a snapshot off its mesh", ("state", "snapshots", 0, "triangles"), lambda a: a + 10 ** 6,
     ["snapshot", "do not fit"]),
    ("negative elapsed", ("elapsed",), -1.0, ["elapsed"]),
    ("domain missing", ("domain",), DELETE, ["domain", "missing"]),
    ("positions halved", ("domain", "positions"), HALF, ["domain.positions"]),
    ("a NaN position", ("domain", "positions"), NAN_FIRST, ["domain.positions", "finite"]),
    ("a NaN node", ("domain", "mesh_source", "x"), NAN_FIRST, ["domain.mesh_source.x", "finite"]),
    ("cells off the nodes", ("domain", "mesh_source", "cells"), lambda a: a + 10 ** 6,
     ["domain.mesh_source.cells", "node indices"]),
    ("facets off the nodes", ("domain", "mesh_source", "facets"), lambda a: -a - 1,
     ["domain.mesh_source.facets", "node indices"]),
    ("an unknown boundary tag", ("domain", "mesh_source", "facet_values"), lambda a: a * 0 + 9,
     ["domain.mesh_source.facet_values", "BED"]),
    ("velocity halved", ("domain", "problem_state", "functions", "u"), HALF,
     ["domain.problem_state.functions.u", "another mesh"]),
    ("a NaN velocity", ("domain", "problem_state", "functions", "u"), NAN_FIRST,
     ["domain.problem_state.functions.u", "finite"]),
    ("a NaN stress multiplier", ("domain", "problem_state", "functions", "sigma_dev"), NAN_FIRST,
     ["domain.problem_state.functions.sigma_dev", "finite"]),
    ("a Coulomb part missing", ("domain", "problem_state", "coulomb"), lambda d: dict(list(d.items())[1:]),
     ["domain.problem_state.coulomb", "keys"]),
    ("material coordinates halved", ("domain", "material_coordinates"), HALF, ["domain.material_coordinates"]),
    ("gate facets off the mesh", ("domain", "gate_facets"), lambda a: np.array([10 ** 6], a.dtype),
     ["domain.gate_facets", "facet indices"]),
    ("stale flag not a bool", ("domain", "operator_stale"), 1, ["domain.operator_stale"]),
]


@pytest.mark.parametrize("case, where, value, words", TREE_CASES, ids=[c[0] for c in TREE_CASES])
def test_a_checkpoint_whose_content_is_wrong_is_refused_naming_the_part(valid_checkpoint, tmp_path, case, where,
                                                                          value, words):
    _, tree = valid_checkpoint
    path = str(tmp_path / "bad.ckpt")
    write_tree(path, changed(tree, where, value))
    refused_call(lambda: CollapseSimulation.from_checkpoint(path, SCENARIO), CheckpointError, [path, *words])


def npz_bytes(**members):
    buffer = io.BytesIO()
    np.savez(buffer, **members)
    return buffer.getvalue()


def damaged_files(valid):
    """(case, bytes of the file, words): files that are not checkpoints at all."""
    data = open(valid, "rb").read()
    text, arrays = arraytree.encode(arraytree.read(valid, classes=(Snapshot,)), classes=(Snapshot,))
    compressed = io.BytesIO()
    np.savez_compressed(compressed, tree=np.array(text), **{f"a{i}": a for i, a in enumerate(arrays)})
    plain_zip = io.BytesIO()
    with zipfile.ZipFile(plain_zip, "w") as archive:
        archive.writestr("notes.txt", "hello")
    return [
        ("empty", b"", ["not an npz archive"]),
        ("truncated", data[: len(data) // 2], ["damaged npz archive"]),
        ("random bytes", bytes(range(256)) * 8, ["not an npz archive"]),
        ("a zip of text", plain_zip.getvalue(), ["members"]),
        ("an npz without a tree", npz_bytes(a0=np.zeros(3)), ["members"]),
        ("compressed members", compressed.getvalue(), ["compressed members"]),
        ("an object array", npz_bytes(tree=np.array("{}"), a0=np.array([{"x": 1}], dtype=object)),
         ["damaged npz archive", "allow_pickle=False"]),
        ("a tree that is not JSON", npz_bytes(tree=np.array("{not json")), ["not JSON"]),
        ("an array index out of range", npz_bytes(tree=np.array('{"__array__": 7}')), ["array index 7"]),
        ("an unknown dataclass", npz_bytes(tree=np.array('{"__dataclass__": "Popen", "fields": {}}')),
         ["'Popen'"]),
        ("a scalar of text", npz_bytes(tree=np.array('{"__scalar__": "<U3", "value": "abc"}')), ["not a number"]),
        ("a tree of a list", npz_bytes(tree=np.array("[1, 2]")), ["not a checkpoint"]),
    ]


def test_files_that_are_not_checkpoints_are_refused_naming_the_file(valid_checkpoint, tmp_path):
    for case, data, words in damaged_files(valid_checkpoint[0]):
        path = str(tmp_path / f"{case.replace(' ', '_')}.ckpt")
        with open(path, "wb") as fh:
            fh.write(data)
        refused_call(lambda: CollapseSimulation.from_checkpoint(path, SCENARIO), CheckpointError, [path, *words])
    refused_call(lambda: CollapseSimulation.from_checkpoint(str(tmp_path), SCENARIO), CheckpointError,
                 [str(tmp_path), "not a readable checkpoint"])


def test_a_pickle_is_never_unpickled(tmp_path):
    marker = tmp_path / "the payload ran"
    path = str(tmp_path / "checkpoint.pkl")
    with open(path, "wb") as fh:
        pickle.dump({"version": CHECKPOINT_VERSION, "payload": Payload(str(marker))}, fh)
    refused_call(lambda: CollapseSimulation.from_checkpoint(path, SCENARIO), CheckpointError,
                 [path, "pickle", "never loaded"])
    assert not marker.exists()
    pickle.loads(open(path, "rb").read())       # the crafted file does run its payload when unpickled
    assert marker.exists()


def test_a_bad_checkpoint_gives_one_warning_then_a_fresh_start(valid_checkpoint, tmp_path):
    _, tree = valid_checkpoint
    path = str(tmp_path / "late.ckpt")
    write_tree(path, changed(tree, ("state", "t"), 5.0))
    messages = []
    sim = resumable_simulation(SCENARIO, path, log=messages.append)
    assert sim.k == 0 and sim.t == 0.0
    assert len(messages) == 1
    check_message(messages[0], ["ignoring the checkpoint", path, "state.t"])


def test_the_script_runs_afresh_past_a_malicious_pickle_without_running_it(tmp_path):
    marker = tmp_path / "the payload ran"
    checkpoint = str(tmp_path / "checkpoint.npz")
    with open(checkpoint, "wb") as fh:
        pickle.dump(Payload(str(marker)), fh)
    out = tmp_path / "run.nc"
    job = simulate("--scenario-json", json.dumps({**COARSE, "t_max": 0.02, "snapshot_times": []}), "--out", str(out),
                   "--checkpoint", checkpoint)
    _, err = job.communicate(timeout=600)
    assert job.returncode == 0, err[-2000:]
    assert not marker.exists()
    warnings = [line for line in err.splitlines() if "ignoring the checkpoint" in line]
    assert len(warnings) == 1 and "pickle" in warnings[0] and checkpoint in warnings[0]
    assert int(open_result(str(out))["steps"]) == 10 and not os.path.exists(checkpoint)


def test_a_checkpoint_written_before_the_first_step_is_accepted(tmp_path):
    """Before the first iteration the relaxed pressure is None and no multipliers are solved: still a valid
    state (the SLURM job cancelled early resumes from such a file)."""
    path = str(tmp_path / "first.ckpt")
    sim = CollapseSimulation(SCENARIO)
    assert sim.problem.state()["relaxed_pressure"] is None and sim.write_checkpoint(path)
    resumed = CollapseSimulation.from_checkpoint(path, SCENARIO)
    assert (resumed.k, resumed.t) == (0, 0.0)
    resumed.step()
    assert resumed.k == 1

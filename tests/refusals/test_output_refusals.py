"""Refusal corpus: a run's output paths (solver/collapse/outputs.py, solver/atomic.py).

An output path the run cannot write (a file where a folder is needed, a
folder where a file is, /proc, a read-only or a full file system) is refused
before the first step, by the command line (``python -m solver run``) and
the simulation script, in one line naming the path, with exit status 2 and
nothing written.  A write that fails at the end leaves nothing under the
final names and keeps the checkpoint, so that a rerun resumes from it.
"""
import json
import os

import pytest
import yaml

from coarse_collapse import COARSE
from refusal_corpus import check_message, read_only_folder, refused_main, script_main, small_file_system
from solver import atomic, cli

pytestmark = pytest.mark.unit

SHORT = {**COARSE, "t_max": 0.02, "snapshot_times": []}


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "one.yaml"
    path.write_text(yaml.safe_dump({**SHORT, "name": "short"}))
    return str(path)


def a_file(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("not a folder")
    return str(path)


def a_folder(tmp_path):
    path = tmp_path / "a_folder"
    path.mkdir()
    return str(path)


#: (case, what --out or --checkpoint is, given tmp_path; which option; words of the message)
BAD_PATHS = [
    ("out is a file", lambda t: a_file(t), "--out", ["a_file", "a folder is needed"]),
    ("out under a file", lambda t: os.path.join(a_file(t), "sub"), "--out", ["a_file", "cannot"]),
    ("out under /proc", lambda t: "/proc/collapse-out", "--out", ["/proc/collapse-out"]),
    ("checkpoint is a folder", lambda t: a_folder(t), "--checkpoint", ["a_folder", "a file is needed"]),
    ("checkpoint under /proc", lambda t: "/proc/run.npz", "--checkpoint", ["/proc/run.npz"]),
    ("checkpoint under a file", lambda t: os.path.join(a_file(t), "run.npz"), "--checkpoint", ["a_file"]),
]


@pytest.mark.parametrize("case, path, option, words", BAD_PATHS, ids=[c[0] for c in BAD_PATHS])
def test_the_command_line_refuses_an_output_path_before_running(config, tmp_path, case, path, option, words):
    where = path(tmp_path)
    out = [] if option == "--out" else ["--out", str(tmp_path / "out")]
    refused_main(cli.main, ["run", config, option, where, *out], words,
                 outputs=[str(tmp_path / "out" / name) for name in cli.OUTPUT_FILES])


SCRIPT_PATHS = [
    ("archive is a folder", lambda t: a_folder(t), "--out", ["a_folder", "a file is needed"]),
    ("archive under /proc", lambda t: "/proc/collapse.nc", "--out", ["/proc/collapse.nc"]),
    ("archive under a file", lambda t: os.path.join(a_file(t), "collapse.nc"), "--out", ["a_file"]),
    ("checkpoint under /proc", lambda t: "/proc/run.npz", "--checkpoint", ["/proc/run.npz"]),
]


@pytest.mark.parametrize("case, path, option, words", SCRIPT_PATHS, ids=[c[0] for c in SCRIPT_PATHS])
def test_the_simulation_script_refuses_an_output_path_before_running(tmp_path, case, path, option, words):
    where = path(tmp_path)
    out = [] if option == "--out" else ["--out", str(tmp_path / "collapse.nc")]
    refused_main(script_main("simulate_collapse"), ["--scenario-json", json.dumps(SHORT), option, where, *out],
                 words, outputs=[str(tmp_path / "collapse.nc")])


def test_outputs_on_a_read_only_file_system_are_refused_before_running(config, tmp_path):
    with read_only_folder() as folder:
        for argv in (["run", config, "--out", os.path.join(folder, "out")],
                     ["run", config, "--checkpoint", os.path.join(folder, "run.npz")]):
            refused_main(cli.main, argv, [folder, "Read-only file system"])
        refused_main(script_main("simulate_collapse"),
                     ["--scenario-json", json.dumps(SHORT), "--out", os.path.join(folder, "collapse.nc")],
                     [folder, "Read-only file system"], outputs=[os.path.join(folder, "collapse.nc")])


def test_outputs_on_a_full_disk_are_refused_before_running(config):
    with small_file_system("64k") as folder:
        refused_main(cli.main, ["run", config, "--out", os.path.join(folder, "out")],
                     [folder, "MB free", "expected"],
                     outputs=[os.path.join(folder, "out", name) for name in cli.OUTPUT_FILES])
        refused_main(script_main("simulate_collapse"),
                     ["--scenario-json", json.dumps(SHORT), "--out", os.path.join(folder, "collapse.nc")],
                     [folder, "MB free"], outputs=[os.path.join(folder, "collapse.nc")])


def test_a_disk_that_fills_during_the_run_leaves_no_partial_outputs_and_keeps_the_checkpoint(config, tmp_path,
                                                                                              monkeypatch, capsys):
    checkpoint = str(tmp_path / "run.npz")
    with small_file_system("1m") as folder:
        # the disk is nearly full when the run ends: fill it after the checks, as another job would
        monkeypatch.setattr(atomic, "FREE_SPACE_MARGIN", 0.0)
        fill = os.path.join(folder, "other job's file")
        from solver.collapse import simulation

        original = simulation.CollapseSimulation.run

        def run_then_fill(self):
            result = original(self)
            try:
                with open(fill, "wb", buffering=0) as fh:
                    while True:
                        fh.write(b"\0" * 4096)
            except OSError:     # the disk is full
                pass
            return result

        monkeypatch.setattr(simulation.CollapseSimulation, "run", run_then_fill)
        out = os.path.join(folder, "out")
        code = cli.main(["run", config, "--out", out, "--checkpoint", checkpoint, "--checkpoint-every", "0"])
        err = capsys.readouterr().err
        assert code == 1
        message = [line for line in err.splitlines() if line.startswith("error:")]
        assert len(message) == 1
        check_message(message[0], [out, "could not be written", f"the checkpoint {checkpoint} is kept"])
        assert sorted(os.listdir(out)) == []
        assert os.path.exists(checkpoint)

"""Refusal corpus: the workflow scripts given a bad archive, a garbage --mesh, or an output path that cannot be
written (a folder, /proc, a read-only or a full file system).

Each case exits with status 2 and one line ``error: <file>: ...`` naming the
file, before any work, with nothing under the final output names.
"""
import json
import os

import pytest

from refusal_corpus import ROOT, read_only_folder, refused_main, script_main, small_file_system
from test_archive_refusals import write_damaged_archives, write_garbage_meshes

pytestmark = pytest.mark.unit

CD = os.path.join(ROOT, "config", "reference", "lagree2011", "staron_cd_a1.42.dat")
SECTIONS = {
    "hard_cases": {"cases": {"a": {}}, "refined": {"h_min": 0.01}},
    "speed_vs_error": {"cases": {"a": {}}, "reference": "mesh", "sweeps": {"mesh": [{}]}},
    "validation": {"a": {"reference": CD, "length_unit": 0.005, "scenario": {}, "meshes": [{}]}},
}


def _summary(name):
    return (["csv", "nc", "figure", "section"],
            lambda nc, o: ["--section-json", json.dumps(SECTIONS[name]), "--csv", o["csv"], "--nc", o["nc"],
                           "--figure", o["figure"], "--section", o["section"], nc])


#: script -> (its outputs in the order it checks them, argv from (archive, {output: path}))
READERS = {
    "deposits_figure": (["out"], lambda nc, o: [nc, "--out", o["out"]]),
    "paper_figure": (["out"], lambda nc, o: ["--figure", "fig06_mu_i_vs_eta1_theta0", "--run", f"reference={nc}",
                                             "--run", f"other={nc}", "--out", o["out"]]),
    "report": (["out"], lambda nc, o: ["--figures", os.path.dirname(o["out"]), "--out", o["out"], nc]),
    "metrics_table": (["csv", "nc"], lambda nc, o: ["--csv", o["csv"], "--nc", o["nc"], nc]),
    **{name: _summary(name) for name in SECTIONS},
}
WRITERS = {
    **READERS,
    "verification_layers": (["csv", "png"], lambda nc, o: ["--ny", "4", "--csv", o["csv"], "--png", o["png"]]),
    "mesh_column": (["out"], lambda nc, o: ["--scenario-json", '{"name": "a"}', "--out", o["out"]]),
}
EXTENSIONS = dict(out=".out", csv=".csv", nc=".nc", figure=".png", png=".png", section=".md")


def output_paths(folder, script):
    return {role: os.path.join(folder, f"{script}-{role}{EXTENSIONS[role]}") for role in WRITERS[script][0]}


@pytest.fixture(scope="module")
def archives(coarse_run, tmp_path_factory):
    return write_damaged_archives(coarse_run, str(tmp_path_factory.mktemp("script-archives")))


#: damage -> what the message names besides the file
BAD_ARCHIVES = {"missing": "does not exist", "text_file": "not a readable NetCDF file",
                "nan_front": "front_position", "scenario_not_json": "attribute scenario"}


@pytest.mark.parametrize("damage", BAD_ARCHIVES)
@pytest.mark.parametrize("script", READERS)
def test_a_script_refuses_a_bad_archive_and_writes_nothing(archives, tmp_path, script, damage):
    _, argv = READERS[script]
    outputs = output_paths(str(tmp_path), script)
    nc = archives[damage]
    message = refused_main(script_main(script), argv(nc, outputs), [nc, BAD_ARCHIVES[damage]],
                           list(outputs.values()))
    assert message.startswith(f"error: {nc}"), message


@pytest.mark.parametrize("garbage", ["text", "empty", "binary", "gmsh_script", "header_only", "no_elements",
                                     "truncated_nodes", "folder", "missing"])
def test_the_simulation_script_refuses_a_garbage_mesh_in_one_line(tmp_path, garbage):
    from test_archive_refusals import MARKER

    mesh = write_garbage_meshes(str(tmp_path / "meshes"))[garbage]
    out = str(tmp_path / "collapse.nc")
    refused_main(script_main("simulate_collapse"), ["--scenario-json", "{}", "--mesh", mesh, "--out", out],
                 [mesh], [out, out + ".failed.nc"])
    assert not os.path.exists(MARKER), "a gmsh script given as --mesh was run"


def _refused_output(archives, folder, script, bad_path):
    """The script's last-checked output at ``bad_path``, the others in ``folder``: refused naming it."""
    roles, argv = WRITERS[script]
    outputs = output_paths(folder, script)
    outputs[roles[-1]] = bad_path
    others = [path for role, path in outputs.items() if role != roles[-1]]
    message = refused_main(script_main(script), argv(archives["good"], outputs), [bad_path, "cannot write"],
                           others)
    assert message.startswith(f"error: {bad_path}: cannot write here"), message
    return message


@pytest.mark.parametrize("script", WRITERS)
def test_an_output_that_is_a_folder_is_refused_first(archives, tmp_path, script):
    folder = tmp_path / "a-folder"
    folder.mkdir()
    _refused_output(archives, str(tmp_path), script, str(folder))
    assert os.listdir(folder) == []


@pytest.mark.parametrize("script", WRITERS)
def test_an_output_under_proc_is_refused_first(archives, tmp_path, script):
    _refused_output(archives, str(tmp_path), script, f"/proc/{script}-output")


@pytest.mark.parametrize("script", WRITERS)
def test_an_output_on_a_read_only_file_system_is_refused_first(archives, tmp_path, script):
    with read_only_folder() as folder:
        bad = os.path.join(folder, f"{script}-output")
        message = _refused_output(archives, str(tmp_path), script, bad)
        assert "Read-only file system" in message
        assert os.listdir(folder) == []


@pytest.mark.parametrize("script", WRITERS)
def test_an_output_on_a_full_disk_is_refused_first(archives, tmp_path, script):
    with small_file_system("64k") as folder:
        bad = os.path.join(folder, f"{script}-output")
        message = _refused_output(archives, str(tmp_path), script, bad)
        assert "MB free" in message
        assert os.listdir(folder) == []

"""Refusal corpus: bad result files (solver.io.archive.open_result) and bad gmsh files (read_mesh_source).

Each bad file is refused with an ArchiveError / ParameterError / OSError whose
one-line message names the file and the key at fault; a failed run archived
as such keeps its odd values and is still read (the sweep and hard-case
summaries count them against it).
"""
import json
import os

import numpy as np
import pytest

from refusal_corpus import refused_call
from solver.errors import ParameterError
from solver.io.archive import ArchiveError, open_result, open_results, scenario_of, write_result

pytestmark = pytest.mark.unit


def _set(name, index, value):
    def change(ds):
        ds[name].values[index] = value
    return change


def _set_scalar(name, value):
    def change(ds):
        ds[name] = ds[name].copy(data=np.float64(value))
    return change


def _attr(name, value):
    def change(ds):
        if value is None:
            del ds.attrs[name]
        else:
            ds.attrs[name] = value
    return change


def _scenario(change):
    """A change of the archive's scenario attribute: ``change(entries)`` edits the recorded settings."""
    def edit(ds):
        entries = json.loads(ds.attrs["scenario"])
        change(entries)
        ds.attrs["scenario"] = json.dumps(entries)
    return edit


#: name -> (change of a good dataset, or raw bytes of the file; what the message must also name)
DAMAGES = {
    "nan_front": (_set("front_position", 3, np.nan), ["front_position", "must be finite"]),
    "inf_wall_thickness": (_set("wall_thickness", -1, np.inf), ["wall_thickness", "must be finite"]),
    "nan_time": (_set("time", 0, np.nan), ["time", "must be finite"]),
    "nan_runout": (_set_scalar("runout", np.nan), ["runout", "must be finite"]),
    "inf_initial_area": (_set_scalar("initial_area", np.inf), ["initial_area"]),
    "nan_surface": (_set("surface_height", (0, 2), np.nan), ["surface_height"]),
    "scenario_not_json": (_attr("scenario", "{not json"), ["attribute scenario", "not valid JSON"]),
    "scenario_a_list": (_attr("scenario", "[1, 2]"), ["attribute scenario", "JSON object"]),
    "scenario_bad_value": (_scenario(lambda e: e.update(dt=-1)), ["attribute scenario", "dt", "-1"]),
    "scenario_unknown_key": (_scenario(lambda e: e.update(etta=1)), ["attribute scenario", "etta", "unknown"]),
    # every setting is recorded: an archive lacking one (an older version's) is refused, not filled in
    "scenario_lacks_a_setting": (_scenario(lambda e: e.pop("accelerator")),
                                 ["attribute scenario", "['accelerator']", "1 settings not recorded", "rerun it"]),
    "scenario_of_one_key": (_attr("scenario", '{"dt": 0.001}'), ["attribute scenario", "settings not recorded"]),
    "scenario_missing": (_attr("scenario", None), ["attribute scenario", "missing"]),
    "scenario_name_mismatch": (_attr("scenario_name", "other"), ["scenario_name", "other"]),
    "foreign_conventions": (_attr("Conventions", "CF-1.6"), ["Conventions", "CF-1.6"]),
    "variable_missing": (lambda ds: ds.drop_vars(["runout"]), ["runout", "missing"]),
    "text_file": (b"not a NetCDF file\n", ["not a readable NetCDF file"]),
    "empty_file": (b"", ["not a readable NetCDF file"]),
    "binary_garbage": (bytes(range(256)) * 8, ["not a readable NetCDF file"]),
}


def write_damaged_archives(run, folder):
    """``{name: path}``: a good archive of ``run`` (``good``), a missing one, and one file per :data:`DAMAGES`."""
    good = os.path.join(folder, "good.nc")
    write_result(run, good)
    paths = dict(good=good, missing=os.path.join(folder, "missing.nc"))
    for name, (damage, _) in DAMAGES.items():
        path = paths[name] = os.path.join(folder, f"{name}.nc")
        if isinstance(damage, bytes):
            with open(path, "wb") as fh:
                fh.write(damage)
            continue
        ds = open_result(good).copy(deep=True)
        ds = damage(ds) or ds
        ds.to_netcdf(path)
    return paths


@pytest.fixture(scope="module")
def archives(coarse_run, tmp_path_factory):
    return write_damaged_archives(coarse_run, str(tmp_path_factory.mktemp("archives")))


@pytest.mark.parametrize("damage", ["missing", *DAMAGES])
def test_open_result_refuses_a_bad_archive_naming_the_file_and_the_key(archives, damage):
    words = ["does not exist"] if damage == "missing" else DAMAGES[damage][1]
    refused_call(lambda: open_result(archives[damage]), ArchiveError, [archives[damage], *words])


def test_two_archives_of_one_scenario_are_refused(archives, tmp_path):
    copy = str(tmp_path / "copy.nc")
    with open(archives["good"], "rb") as src, open(copy, "wb") as dst:
        dst.write(src.read())
    refused_call(lambda: open_results([archives["good"], copy]), ArchiveError, [copy, archives["good"]])


def test_scenario_of_names_the_file_and_a_good_archive_passes(archives):
    ds = open_result(archives["good"])
    assert scenario_of(ds).name == ds.attrs["scenario_name"]
    ds.attrs["scenario"] = "{"
    refused_call(lambda: scenario_of(ds), ArchiveError, [archives["good"], "attribute scenario"])


def test_a_failed_run_keeps_its_odd_values_and_the_hard_cases_count_them(archives, tmp_path):
    """A run archived as failed (--keep-failed) may stop on a NaN: it is read, and fails the finite check."""
    from study import hard_cases

    ds = open_result(archives["good"]).copy(deep=True)
    ds["front_position"].values[-1] = np.nan
    ds.attrs["stop_reason"] = "failed: scenario 'x', step 60: NaN in the velocity"
    path = str(tmp_path / "failed.nc")
    ds.to_netcdf(path)
    read = open_result(path)
    assert np.isnan(read["front_position"].values[-1])
    row = hard_cases.run_row("case", 0, read)
    assert not row["completed"] and not row["finite"] and not row["passed"]
    assert "front_position" in row["non_finite"]


# --- gmsh files given as --mesh -------------------------------------------------------------------------

MARKER = "/tmp/refusal-corpus-gmsh-script-ran"

#: name -> (contents, exception, what the message must also name)
MESHES = {
    "text": (b"hello\nworld\n", ParameterError, ["not a gmsh mesh file"]),
    "empty": (b"", ParameterError, ["not a gmsh mesh file"]),
    "binary": (bytes(range(256)) * 4, ParameterError, ["not a gmsh mesh file"]),
    "gmsh_script": (f'SystemCall "touch {MARKER}";\n'.encode(), ParameterError, ["not a gmsh mesh file"]),
    "header_only": (b"$MeshFormat\n", ParameterError, ["not a readable gmsh mesh"]),
    "no_elements": (b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n", ParameterError, ["no linear triangles"]),
    "truncated_nodes": (b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2 1 2\n", ParameterError,
                        ["not a readable gmsh mesh"]),
}


def write_garbage_meshes(folder):
    """``{name: path}`` of every :data:`MESHES` file, a folder and a missing file."""
    os.makedirs(folder, exist_ok=True)
    paths = {}
    for name, (contents, _, _) in MESHES.items():
        paths[name] = os.path.join(folder, f"{name}.msh")
        with open(paths[name], "wb") as fh:
            fh.write(contents)
    paths["folder"] = os.path.join(folder, "folder.msh")
    os.makedirs(paths["folder"], exist_ok=True)
    paths["missing"] = os.path.join(folder, "missing.msh")
    return paths


MESH_CASES = {**{name: (exc, words) for name, (_, exc, words) in MESHES.items()},
              "folder": (IsADirectoryError, ["is a folder"]), "missing": (FileNotFoundError, ["does not exist"])}


@pytest.mark.parametrize("name", MESH_CASES)
def test_read_mesh_source_refuses_a_garbage_file_naming_it(tmp_path, name):
    from solver.mesh.generation import read_mesh_source

    if os.path.exists(MARKER):
        os.remove(MARKER)
    path = write_garbage_meshes(str(tmp_path))[name]
    exception, words = MESH_CASES[name]
    refused_call(lambda: read_mesh_source(path), exception, [path, *words])
    assert not os.path.exists(MARKER), "a gmsh script given as a mesh was run"


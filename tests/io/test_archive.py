"""NetCDF archive of a run: CF/UGRID layout, units from the field registry, round trip, atomic writes."""
import json
import os
import re

import numpy as np
import pytest

from solver.io.archive import (CONVENTIONS, ArchiveError, metrics_row, open_result, recomputed_metrics,
                            scenario_of, snapshot_meshes, write_result)
from solver.collapse.simulation import run_collapse
from solver.fields import CELL_FIELDS, METRICS, NODE_FIELDS, TIME_SERIES
from solver.collapse.scenario import Scenario

pytestmark = pytest.mark.unit

#: the page that documents the archive (its section "The archive")
ARCHIVE_DOCS = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "docs",
                            "pipeline.md")


@pytest.fixture(scope="module")
def archived(tmp_path_factory):
    scenario = Scenario(name="tiny", law="mu_i", h_min=0.01, h_max=0.02, dt=2e-3, dt_control="fixed", t_max=0.03,
                        remesh_every=5, snapshot_times=(0.01, 0.02))
    result = run_collapse(scenario)
    path = str(tmp_path_factory.mktemp("archive") / "tiny.nc")
    write_result(result, path)
    return result, path


def test_file_is_complete_and_nothing_partial_left(archived):
    result, path = archived
    assert os.listdir(os.path.dirname(path)) == ["tiny.nc"]
    ds = open_result(path)
    assert ds.attrs["Conventions"] == CONVENTIONS
    assert json.loads(ds.attrs["scenario"])["name"] == "tiny" and scenario_of(ds) == result.scenario
    assert ds.attrs["code_version"] and "dolfinx" in json.loads(ds.attrs["package_versions"])
    assert ds.attrs["wall_time_s"] == pytest.approx(result.metrics["wall_time"])


def test_time_series_and_metrics_carry_registry_units(archived):
    result, path = archived
    ds = open_result(path)
    assert ds.sizes["time"] == result.metrics["steps"] == 15
    for name, field in {**TIME_SERIES, **METRICS}.items():
        assert ds[name].attrs["units"] == field.units and ds[name].attrs["long_name"] == field.long_name
    np.testing.assert_array_equal(ds["front_position"].values, result.time_series["front_position"])
    recomputed = recomputed_metrics(ds)
    for name, value in recomputed.items():
        assert value == pytest.approx(result.metrics[name], rel=1e-12, abs=1e-15)
    row = metrics_row(path)
    assert row["scenario"] == "tiny" and row["steps"] == 15


def documented_standard_names():
    """The variables docs/pipeline.md says carry a CF standard name (``mesh<k>_time`` for every snapshot's)."""
    text = open(ARCHIVE_DOCS, encoding="utf-8").read()
    sentence = re.search(r"\*\*CF standard names\*\*: only (.*?) carry one", text, re.S)
    assert sentence, "docs/pipeline.md: the paragraph '**CF standard names**: only ... carry one' is missing"
    return set(re.findall(r"`([^`]+)`", sentence.group(1)))


def test_cf_standard_names_exactly_where_the_docs_say(archived):
    """``time`` on the times since release; every other variable none (docs/pipeline.md and solver/fields.py say why)."""
    _, path = archived
    ds = open_result(path)
    named = {}
    for name, variable in ds.variables.items():
        if "standard_name" in variable.attrs:
            named.setdefault(re.sub(r"^mesh\d+_", "mesh<k>_", name), set()).add(variable.attrs["standard_name"])
    assert named == {"time": {"time"}, "snapshot_time": {"time"}, "mesh<k>_time": {"time"}}
    assert set(named) == documented_standard_names()
    assert all(f"mesh{k}_time" in ds.variables for k in range(ds.sizes["snapshot"]))


def test_one_ugrid_mesh_per_snapshot(archived):
    result, path = archived
    ds = open_result(path)
    # two requested snapshots and the final state
    assert ds.sizes["snapshot"] == 3 == len(result.snapshots)
    np.testing.assert_allclose(ds["snapshot_time"].values, [0.01, 0.02, 0.03], atol=1e-12)
    for k, snap in enumerate(result.snapshots):
        m = ds[f"mesh{k}"].attrs
        assert m["cf_role"] == "mesh_topology" and m["topology_dimension"] == 2
        assert m["node_coordinates"] == f"mesh{k}_node_x mesh{k}_node_y"
        faces = ds[m["face_node_connectivity"]]
        assert faces.attrs["cf_role"] == "face_node_connectivity" and faces.attrs["start_index"] == 0
        assert faces.shape == (len(snap.triangles), 3)
        assert ds[m["boundary_node_connectivity"]].attrs["cf_role"] == "boundary_node_connectivity"
        for name, field in NODE_FIELDS.items():
            var = ds[f"mesh{k}_{name}"]
            assert (var.attrs["mesh"], var.attrs["location"], var.attrs["units"]) == (f"mesh{k}", "node", field.units)
            assert var.sizes[f"mesh{k}_nNodes"] == len(snap.vertices)
        for name, field in CELL_FIELDS.items():
            var = ds[f"mesh{k}_{name}"]
            assert (var.attrs["location"], var.attrs["units"]) == ("face", field.units)
            assert var.sizes[f"mesh{k}_nFaces"] == len(snap.triangles)
    meshes = snapshot_meshes(ds)
    last = meshes[-1]
    # counter-clockwise triangles; the final state is stored before the last
    # mesh move, so its area is the one recorded after the step before
    x, y, t = last["x"], last["y"], last["triangles"]
    area = 0.5 * ((x[t[:, 1]] - x[t[:, 0]]) * (y[t[:, 2]] - y[t[:, 0]])
                  - (x[t[:, 2]] - x[t[:, 0]]) * (y[t[:, 1]] - y[t[:, 0]]))
    assert np.all(area > 0)
    assert area.sum() == pytest.approx(float(ds["area"][-2]), rel=1e-12)
    # the boundary edges close a loop and carry the four kinds' flags
    edges = last["boundary_edges"]
    np.testing.assert_array_equal(edges[1:, 0], edges[:-1, 1])
    assert set(np.unique(last["boundary_kinds"])) <= {1, 2, 3, 4}
    # the stored surface profile is the highest boundary point at each x; the highest vertex may lie
    # between two x of the grid (measured 3.4e-8 m above the profile's highest value)
    h = ds["surface_height"].values[-1]
    assert h.max() <= y.max() + 1e-12 and h.max() == pytest.approx(y.max(), abs=1e-6)


def test_damaged_or_foreign_files_are_rejected(archived, tmp_path):
    _, path = archived
    data = open(path, "rb").read()
    truncated = tmp_path / "truncated.nc"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(ArchiveError, match="not a readable NetCDF file"):
        open_result(str(truncated))
    with pytest.raises(ArchiveError, match="does not exist"):
        open_result(str(tmp_path / "missing.nc"))
    ds = open_result(path).drop_vars(["runout"])
    ds.attrs["Conventions"] = "CF-1.11 UGRID-1.0"
    foreign = tmp_path / "foreign.nc"
    ds.to_netcdf(foreign)
    with pytest.raises(ArchiveError, match=r"variables missing from the result file"):
        open_result(str(foreign))


def test_the_scenario_attribute_records_every_setting(archived):
    """Every key of Scenario.defaults(), numerics included, is written explicitly, at its default or not."""
    recorded = json.loads(open_result(archived[1]).attrs["scenario"])
    assert set(recorded) == set(Scenario.defaults())
    assert recorded["accelerator"] == Scenario.defaults()["accelerator"]      # a default, recorded all the same

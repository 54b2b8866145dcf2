"""Archived results: one NetCDF file per run (CF-1.11, UGRID-1.0), and reading them back.

Layout of a file (names of the variables; ``k`` numbers the snapshots)::

    time(time)                          per-step diagnostics, solver.fields.TIME_SERIES
    <diagnostic>(time)
    snapshot_time(snapshot)             times of the stored states
    x(x), surface_height(snapshot, x)   free-surface profiles h(x, t)
    mesh<k>                             UGRID mesh topology of snapshot k (the mesh
                                        changes at every remeshing, so each
                                        snapshot has its own)
    mesh<k>_node_x/_node_y, mesh<k>_face_nodes, mesh<k>_boundary_nodes,
    mesh<k>_face_x/_face_y (centroids), mesh<k>_boundary_kind
    mesh<k>_<field>                     on nodes (P1 values at vertices:
                                        solver.fields.NODE_FIELDS) or faces
                                        (cell means: solver.fields.CELL_FIELDS)
    <metric>                            scalars, solver.fields.METRICS (and, if the run
                                        recorded them, SOLVER_COSTS and RUN_EVENTS)
    initial_area                        area of the initial column

Global attributes hold the whole scenario (JSON), the code version (git
commit), package versions, the stop reason and the wall time.  The P2
velocity and the DG1 fields are not stored at their degrees of freedom:
UGRID has no place for them, so they are sampled at vertices (P2) or
averaged per cell (DG1), as the names' ``long_name`` says.

Files are written to ``<path>.part`` and renamed, so a file with the final
name is always complete.
"""
from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
from typing import Dict, List

import numpy as np

from solver import runtime
from solver.errors import ParameterError
from solver.fields import (BED_X, BED_Y, CELL_FIELDS, INITIAL_AREA, METRICS, NODE_FIELDS, RUN_EVENTS, SNAPSHOT_TIME,
                           SOLVER_COSTS, SURFACE_HEIGHT, TIME, TIME_SERIES)
from solver.mesh.tags import BED, FREE_SURFACE, GATE, WALL
from solver.atomic import atomic_output

CONVENTIONS = "CF-1.11 UGRID-1.0"
BOUNDARY_FLAGS = {"bed": BED, "upper_wall": WALL, "gate": GATE, "free_surface": FREE_SURFACE}
REFERENCE = ("I. R. Ionescu, A. Mangeney, F. Bouchut, O. Roche, Viscoplastic modelling of granular column "
             "collapse with pressure-dependent rheology, J. Non-Newtonian Fluid Mech. 219 (2015)")


class ArchiveError(ParameterError):
    """A result file cannot be used: the key is the file, the rule what is wrong with it."""


def code_version():
    """Git commit of the solver's repository (``-dirty`` with uncommitted changes), or ``unknown``."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                check=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, check=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit + ("-dirty" if dirty else "")


def package_versions():
    import importlib.metadata as md

    import dolfinx
    import petsc4py

    out = {"python": platform.python_version(), "dolfinx": dolfinx.__version__,
           "petsc4py": petsc4py.__version__}
    for name in ("numpy", "scipy", "gmsh", "xarray", "netCDF4", "basix", "fenics-ufl", "fenics-ffcx"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            pass
    return out


def _mesh_variables(k, snapshot):
    """xarray variables of the UGRID mesh ``mesh<k>`` and its fields."""
    import xarray as xr

    m = f"mesh{k}"
    nodes, faces, bounds = f"{m}_nNodes", f"{m}_nFaces", f"{m}_nBoundaries"
    x, tri = snapshot.vertices, snapshot.triangles.astype(np.int32)
    centroid = x[tri].mean(axis=1)
    coords_node, coords_face = f"{m}_node_x {m}_node_y", f"{m}_face_x {m}_face_y"
    out = {
        m: xr.DataArray(np.int32(0), attrs=dict(
            cf_role="mesh_topology", topology_dimension=np.int32(2), long_name=f"mesh at t = {snapshot.time:.4f} s",
            node_coordinates=coords_node, face_node_connectivity=f"{m}_face_nodes",
            face_dimension=faces, face_coordinates=coords_face,
            boundary_node_connectivity=f"{m}_boundary_nodes")),
        f"{m}_time": xr.DataArray(np.float64(snapshot.time), attrs=TIME.cf_attributes()),
        f"{m}_node_x": xr.DataArray(x[:, 0], dims=nodes, attrs=BED_X.cf_attributes()),
        f"{m}_node_y": xr.DataArray(x[:, 1], dims=nodes, attrs=BED_Y.cf_attributes()),
        f"{m}_face_x": xr.DataArray(centroid[:, 0], dims=faces, attrs=dict(units="m", long_name="x of the face centroid")),
        f"{m}_face_y": xr.DataArray(centroid[:, 1], dims=faces, attrs=dict(units="m", long_name="y of the face centroid")),
        f"{m}_face_nodes": xr.DataArray(tri, dims=(faces, "nMaxFaceNodes"), attrs=dict(
            cf_role="face_node_connectivity", start_index=np.int32(0), long_name="vertices of each triangle, counter-clockwise")),
        f"{m}_boundary_nodes": xr.DataArray(snapshot.boundary_edges.astype(np.int32), dims=(bounds, "Two"), attrs=dict(
            cf_role="boundary_node_connectivity", start_index=np.int32(0), long_name="boundary edges, counter-clockwise")),
        f"{m}_boundary_kind": xr.DataArray(snapshot.boundary_kinds.astype(np.int8), dims=bounds, attrs=dict(
            long_name="boundary condition of the edge", flag_values=np.array(list(BOUNDARY_FLAGS.values()), np.int8),
            flag_meanings=" ".join(BOUNDARY_FLAGS))),
    }
    for name, field in NODE_FIELDS.items():
        out[f"{m}_{name}"] = xr.DataArray(snapshot.node_fields[name], dims=nodes, attrs=dict(
            **field.cf_attributes(), mesh=m, location="node",
            coordinates=f"{coords_node} {m}_time"))
    for name, field in CELL_FIELDS.items():
        out[f"{m}_{name}"] = xr.DataArray(snapshot.cell_fields[name], dims=faces, attrs=dict(
            **field.cf_attributes(), mesh=m, location="face",
            coordinates=f"{coords_face} {m}_time"))
    return out


def result_dataset(result, attrs=None):
    """The :class:`xarray.Dataset` of a :class:`~solver.collapse.simulation.CollapseResult`."""
    import xarray as xr

    data = {}
    for name, field in TIME_SERIES.items():
        if name != "time":
            data[name] = xr.DataArray(np.asarray(result.time_series[name]), dims="time", attrs=field.cf_attributes())
    snaps = result.snapshots
    x_grid = snaps[0].surface_x if snaps else np.zeros(0)
    data["snapshot_time"] = xr.DataArray(np.array([s.time for s in snaps]), dims="snapshot",
                                         attrs=SNAPSHOT_TIME.cf_attributes())
    data["surface_height"] = xr.DataArray(np.array([s.surface_h for s in snaps]).reshape(len(snaps), len(x_grid)),
                                          dims=("snapshot", "x"),
                                          attrs=dict(**SURFACE_HEIGHT.cf_attributes(), coordinates="snapshot_time"))
    for k, snapshot in enumerate(snaps):
        data.update(_mesh_variables(k, snapshot))
    for name, field in {**METRICS, **SOLVER_COSTS, **RUN_EVENTS}.items():
        if name in result.metrics:
            data[name] = xr.DataArray(result.metrics[name], attrs=field.cf_attributes())
    data["initial_area"] = xr.DataArray(result.initial_area, attrs=INITIAL_AREA.cf_attributes())
    coords = dict(time=xr.DataArray(np.asarray(result.time_series["time"]), dims="time", attrs=TIME.cf_attributes()),
                  x=xr.DataArray(x_grid, dims="x", attrs=BED_X.cf_attributes()))
    scenario = result.scenario
    global_attrs = dict(
        Conventions=CONVENTIONS, title=f"Granular column collapse, scenario '{scenario.name}'",
        source="solver (viscoplastic granular flow on DOLFINx, P2/P1/DG1, ALG2, backward Euler)",
        references=REFERENCE, history=f"{datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')} "
                                       "written by solver.io.archive",
        scenario_name=scenario.name, scenario=json.dumps(scenario.as_dict(), sort_keys=True),
        stop_reason=result.stop_reason, code_version=code_version(),
        package_versions=json.dumps(package_versions(), sort_keys=True),
        wall_time_s=float(result.metrics["wall_time"]), host=platform.node())
    global_attrs.update(attrs or {})
    return xr.Dataset(data, coords=coords, attrs=global_attrs)


def _check_hdf5_order():
    if runtime.netcdf_after_dolfinx():
        raise RuntimeError("netCDF4 must be imported before dolfinx (call solver.runtime.configure() first): "
                           "dolfinx loads the system HDF5 globally and netCDF4's own HDF5 would crash on writing")


def write_atomic(dataset, path):
    """Write ``dataset`` to ``path`` via ``path.part`` (zlib level 4)."""
    _check_hdf5_order()
    encoding = {name: {"zlib": True, "complevel": 4} for name, v in dataset.variables.items() if v.ndim > 0}
    with atomic_output(path) as partial:
        dataset.to_netcdf(partial, engine="netcdf4", format="NETCDF4", encoding=encoding)


def write_result(result, path, attrs=None):
    write_atomic(result_dataset(result, attrs), path)


REQUIRED = ("time", "front_position", "wall_thickness", "area", "initial_area", "snapshot_time", "surface_height",
            *METRICS)
#: What the post-processing reads of a completed run (fronts, deposits, mass balance): it must be finite there.
#: A failed run (:func:`run_failed`) is exempt: it stopped on what went wrong, NaN included, and its summaries
#: (study/hard_cases.py, study/speed_vs_error.py) count that against it.  The mesh fields are not checked:
#: the hard-case summary reports a non-finite field as a failed check (study.hard_cases.non_finite).
FINITE = ("time", "front_position", "wall_thickness", "area", "initial_area", "snapshot_time", "surface_height",
          "runout", "final_height", "front_stop_time", "end_time", "mass_drift", "max_mass_deviation", "steps")


def open_result(path):
    """Load a result file and check it; :class:`ArchiveError` names the file, the key, the value and the rule.

    The checks are the one owner of what a post-processing script may assume
    of an archive: a readable NetCDF file of the project's conventions with
    every :data:`REQUIRED` variable, a ``scenario`` attribute that is a valid
    scenario (:func:`scenario_of`) named as ``scenario_name`` says, and, for a
    run that did not fail, finite :data:`FINITE` variables.
    """
    import xarray as xr

    if not os.path.isfile(path):
        raise ArchiveError(path, None, "result file does not exist")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds = ds.load()
    except Exception as err:  # netCDF4 raises OSError, RuntimeError or ValueError on damaged files
        raise ArchiveError(path, None, f"not a readable NetCDF file ({type(err).__name__}: "
                                       f"{_first_line(err)})") from None
    ds.encoding["source"] = path      # names the file in the messages of scenario_of
    if CONVENTIONS not in str(ds.attrs.get("Conventions", "")):
        raise ArchiveError(path, ds.attrs.get("Conventions"), f"Conventions must include '{CONVENTIONS}'")
    missing = [name for name in REQUIRED if name not in ds.variables]
    if missing:
        raise ArchiveError(path, missing, "variables missing from the result file")
    scenario = scenario_of(ds)
    if ds.attrs.get("scenario_name") != scenario.name:
        raise ArchiveError(f"{path}: attribute scenario_name", ds.attrs.get("scenario_name"),
                           f"must be the name of the stored scenario, {scenario.name!r}")
    if not run_failed(ds):
        _check_finite(ds, path)
    return ds


def _first_line(err):
    """The first line of an exception's message (a refusal is one line; some libraries' messages are not)."""
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def _check_finite(ds, path):
    if ds.sizes.get("time", 0) == 0:
        raise ArchiveError(f"{path}: time", "0 steps", "a completed run has at least one time step")
    for name in FINITE:
        values = np.asarray(ds[name].values, dtype=float)
        bad = np.flatnonzero(~np.isfinite(values.ravel()))
        if len(bad):
            where = f" at index {np.unravel_index(bad[0], values.shape)[0]}" if values.ndim else ""
            raise ArchiveError(f"{path}: {name}", float(values.ravel()[bad[0]]),
                               f"must be finite in a completed run{where} ({len(bad)} non-finite values; "
                               f"stop_reason {ds.attrs.get('stop_reason', '')!r})")


def open_results(paths):
    """``{scenario name: dataset}`` of several result files (in the given order), via :func:`open_result`;
    two files of one scenario are refused (the second would silently replace the first)."""
    out, sources = {}, {}
    for path in paths:
        ds = open_result(path)
        name = ds.attrs["scenario_name"]
        if name in out:
            raise ArchiveError(path, name, f"a second result file of this scenario (the first: {sources[name]})")
        out[name], sources[name] = ds, path
    return out


def scenario_of(ds):
    """The :class:`~solver.collapse.scenario.Scenario` stored in a result dataset; :class:`ArchiveError` names the file
    (the dataset's source) when the ``scenario`` attribute is missing, not JSON or not a valid scenario."""
    from solver.collapse.scenario import Scenario
    from solver.collapse.schema import short

    key = f"{ds.encoding.get('source', 'result dataset')}: attribute scenario"
    text = ds.attrs.get("scenario")
    if not isinstance(text, str):
        raise ArchiveError(key, text, "must be the scenario as a JSON object (the attribute is missing)")
    try:
        entries = json.loads(text)
    except ValueError as err:
        raise ArchiveError(key, short(text), f"not valid JSON ({err})") from None
    if not isinstance(entries, dict):
        raise ArchiveError(key, short(text), "must be a JSON object of scenario keys")
    # every setting is recorded (Scenario.as_dict): one that is missing is not filled in from today's defaults,
    # which may not be the ones the run had
    missing = sorted(set(Scenario.keys()) - set(entries))
    if missing:
        raise ArchiveError(key, missing[:6] + (["..."] if len(missing) > 6 else []),
                           f"{len(missing)} settings not recorded (an archive of an older version): rerun it")
    try:
        return Scenario.from_dict(entries)
    except ParameterError as err:
        raise ArchiveError(f"{key}: {err.key}", err.value, _first_line(err.rule)) from None
    except (TypeError, ValueError) as err:       # a constructor's own checks, whatever their type
        raise ArchiveError(key, short(text), f"not a valid scenario ({_first_line(err)})") from None


def run_failed(ds):
    """Whether an archived run failed: archived with ``--keep-failed``, its ``stop_reason`` is
    "failed: <cause>" (the failed result of solver.collapse.simulation)."""
    return str(ds.attrs.get("stop_reason", "")).startswith("failed")


def snapshot_meshes(ds) -> List[Dict]:
    """Each stored snapshot as ``dict(time, x, y, triangles, boundary_edges, boundary_kinds, node, face)``."""
    out = []
    for k in range(ds.sizes.get("snapshot", 0)):
        m = f"mesh{k}"
        out.append(dict(
            time=float(ds[f"{m}_time"]), x=ds[f"{m}_node_x"].values, y=ds[f"{m}_node_y"].values,
            triangles=ds[f"{m}_face_nodes"].values, boundary_edges=ds[f"{m}_boundary_nodes"].values,
            boundary_kinds=ds[f"{m}_boundary_kind"].values,
            node={name: ds[f"{m}_{name}"].values for name in NODE_FIELDS},
            face={name: ds[f"{m}_{name}"].values for name in CELL_FIELDS}))
    return out


def recomputed_metrics(ds):
    """r_f, h_f, t_f and the mass balance recomputed from the archived time series."""
    from solver.collapse.diagnostics import deposit_metrics

    scenario = scenario_of(ds)
    return deposit_metrics(ds["time"].values, ds["front_position"].values, ds["wall_thickness"].values,
                           ds["area"].values, float(ds["initial_area"]), scenario.r0, scenario.front_stop_speed)


#: Scenario keys that describe a run in the metrics table.
DESCRIPTORS = ("law", "eta", "theta", "gate", "bed", "mu_b", "mu_w", "h_min", "h_max", "dt")


def metrics_row(path, tolerance=1e-9):
    """One row of the metrics table from a result file.

    r_f, h_f, t_f and the mass balance are recomputed from the archived time
    series and must equal the stored values (else the file is inconsistent).
    """
    ds = open_result(path)
    scenario = scenario_of(ds)
    recomputed = recomputed_metrics(ds)
    for name, value in recomputed.items():
        stored = float(ds[name])
        if not abs(value - stored) <= tolerance * max(1.0, abs(stored)):
            raise ArchiveError(path, {name: stored}, f"stored metric differs from its recomputation {value!r}")
    row = dict(scenario=scenario.name, **{key: getattr(scenario, key) for key in DESCRIPTORS})
    row.update(recomputed)
    for name in METRICS:
        row.setdefault(name, ds[name].item())
    row["stop_reason"] = ds.attrs.get("stop_reason", "")
    return row


def metrics_dataset(rows):
    """The metrics table as a CF dataset with a ``scenario`` dimension."""
    import xarray as xr

    names = [row["scenario"] for row in rows]
    data = {}
    for name, field in METRICS.items():
        data[name] = xr.DataArray(np.array([row[name] for row in rows]), dims="scenario", attrs=field.cf_attributes())
    for key in DESCRIPTORS:
        values = [row[key] for row in rows]
        if isinstance(values[0], bool):
            values = np.array(values, dtype=np.int8)
            attrs = dict(long_name=key, flag_values=np.array([0, 1], np.int8), flag_meanings="false true")
        elif isinstance(values[0], str):
            values, attrs = np.array(values, dtype=object), dict(long_name=key)
        else:
            values, attrs = np.array(values, dtype=float), dict(long_name=key)
        data[key] = xr.DataArray(values, dims="scenario", attrs=attrs)
    data["stop_reason"] = xr.DataArray(np.array([row["stop_reason"] for row in rows], dtype=object), dims="scenario")
    return xr.Dataset(data, coords=dict(scenario=xr.DataArray(np.array(names, dtype=object), dims="scenario",
                                                                attrs=dict(long_name="scenario name"))),
                      attrs=dict(Conventions="CF-1.11", title="Metrics of every scenario of the collapse study",
                                 references=REFERENCE, code_version=code_version()))


def rows_dataset(rows, title, column_attrs=None):
    """A table (list of dicts with the same keys) as a CF dataset with a ``row`` dimension.

    ``column_attrs``: ``{column: {"long_name": ..., "units": ...}}``.
    """
    import xarray as xr

    data = {}
    for key in rows[0]:
        values = [row[key] for row in rows]
        if isinstance(values[0], str):
            values = np.array(values, dtype=object)
        elif isinstance(values[0], (bool, np.bool_)):
            values = np.array(values, dtype=np.int8)
        data[key] = xr.DataArray(np.asarray(values), dims="row", attrs=(column_attrs or {}).get(key, {}))
    return xr.Dataset(data, coords=dict(row=np.arange(len(rows))), attrs=dict(
        Conventions="CF-1.11", title=title, references=REFERENCE, code_version=code_version()))

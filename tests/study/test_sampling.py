"""study.sampling: a stored P1 field at points, as matplotlib's LinearTriInterpolator gives it, without matplotlib."""
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.tri import LinearTriInterpolator, Triangulation

from study.sampling import final_surface, locate, nearest_state, sample, vertical_profile

#: Largest difference from LinearTriInterpolator allowed, relative to the largest |value| of the field:
#: both interpolate linearly on the same triangles, so they differ by round-off only.
AGREEMENT = 1e-12


def l_shaped_snapshot():
    """An L-shaped mesh of six triangles (the notch [1, 2] x [1, 2] is outside) with a linear and a
    non-linear node field."""
    x = np.array([0.0, 1.0, 2.0, 0.0, 1.0, 2.0, 0.0, 1.0])
    y = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0])
    triangles = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4], [3, 4, 7], [3, 7, 6]])
    return dict(x=x, y=y, triangles=triangles, node={"linear": 1.0 + 2.0 * x - 3.0 * y, "bumpy": np.sin(3 * x * y)})


def matplotlib_sample(snap, name, x, y):
    tri = Triangulation(snap["x"], snap["y"], snap["triangles"])
    return np.ma.filled(LinearTriInterpolator(tri, snap["node"][name])(x, y), np.nan)


def assert_agrees_with_matplotlib(snap, x, y):
    for name, values in snap["node"].items():
        ours, theirs = sample(snap, name, x, y), matplotlib_sample(snap, name, x, y)
        assert np.array_equal(np.isnan(ours), np.isnan(theirs)), name
        scale = max(np.abs(values).max(), 1e-300)
        assert np.nanmax(np.abs(ours - theirs)) <= AGREEMENT * scale, name


@pytest.mark.unit
def test_a_linear_field_is_reproduced_inside_and_nan_outside():
    snap = l_shaped_snapshot()
    x = np.array([0.5, 1.5, 0.25, 1.0, 2.0, 1.5, 3.0, -0.1, 0.0])
    y = np.array([0.5, 0.5, 1.75, 1.0, 1.0, 1.5, 0.5, 0.5, 2.0])
    values = sample(snap, "linear", x, y)
    inside = np.array([True, True, True, True, True, False, False, False, True])
    assert np.array_equal(np.isfinite(values), inside)
    assert np.allclose(values[inside], 1.0 + 2.0 * x[inside] - 3.0 * y[inside], rtol=0, atol=1e-14)
    triangle, weights = locate(snap, x, y)
    assert np.array_equal(triangle >= 0, inside)
    assert np.allclose(weights[inside].sum(axis=1), 1.0) and np.isnan(weights[~inside]).all()
    # the nodes themselves, the shape of the input kept
    assert np.allclose(sample(snap, "bumpy", snap["x"], snap["y"]), snap["node"]["bumpy"], rtol=0, atol=1e-15)
    assert sample(snap, "linear", np.zeros((2, 3)) + 0.5, 0.5).shape == (2, 3)


@pytest.mark.unit
def test_the_l_shaped_mesh_agrees_with_matplotlib():
    snap = l_shaped_snapshot()
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-0.2, 2.2, 5000), rng.uniform(-0.2, 2.2, 5000)
    assert_agrees_with_matplotlib(snap, x, y)


@pytest.mark.unit
def test_nearest_state():
    times = [0.06, 0.12, 0.2]
    assert [nearest_state(times, t) for t in (0.0, 0.1, 0.17, 0.2, 0.5, None)] == [0, 1, 2, 2, 2, 2]


@pytest.mark.unit
def test_the_claims_do_not_load_matplotlib():
    code = "import sys, study.claims; sys.exit('matplotlib' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


@pytest.fixture(scope="module")
def archived_snapshots(tmp_path_factory):
    """The stored states of a short constant-viscosity collapse on a 5-10 mm mesh (about 1000 triangles)."""
    from solver.collapse.scenario import Scenario
    from solver.collapse.simulation import CollapseSimulation
    from solver.io.archive import open_result, snapshot_meshes, write_result

    scenario = Scenario(law="constant", eta=1.0, h_min=0.005, h_max=0.01, dt=0.001, t_max=0.02,
                        snapshot_times=[0.01])
    path = str(tmp_path_factory.mktemp("sampling") / "collapse.nc")
    write_result(CollapseSimulation(scenario).run(), path)
    ds = open_result(path)
    return ds, snapshot_meshes(ds)


@pytest.mark.verification
def test_an_archived_snapshot_agrees_with_matplotlib(archived_snapshots):
    ds, snaps = archived_snapshots
    rng = np.random.default_rng(0)
    for snap in snaps:
        assert len(snap["triangles"]) > 1000
        top, front = snap["y"].max(), snap["x"].max()
        lines = np.linspace(0.01, front - 0.01, 40)
        x = np.concatenate([rng.uniform(-0.01, front + 0.01, 20000), snap["x"], np.repeat(lines, 120)])
        y = np.concatenate([rng.uniform(-0.01, top + 0.01, 20000), snap["y"],
                            np.tile(np.linspace(0.0, top, 120), lines.size)])
        assert_agrees_with_matplotlib(snap, x, y)
        y_line, speed = vertical_profile(snap, "speed", 0.1, samples=50)
        assert np.array_equal(speed, sample(snap, "speed", np.full(50, 0.1), y_line), equal_nan=True)
        assert np.isfinite(speed[0])        # x = 0.1 m on the bed is in the mass
    x, h = final_surface(ds)
    assert x.shape == h.shape and h.max() > 0

"""The validation family (study/validation.py): the reference file, the front, the run set, the checks."""
import os

import numpy as np
import pytest

from solver.errors import ParameterError
from solver.yamlfile import load_yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CD = os.path.join(ROOT, "config", "reference", "lagree2011", "staron_cd_a1.42.dat")
H0, D = 0.324, 0.005

pytestmark = pytest.mark.unit


def test_the_contact_dynamics_profiles_are_read_at_seven_times_and_their_fronts_are_the_reference_numbers():
    from study.validation import front, read_profiles

    profiles = read_profiles(CD, D)
    assert len(profiles) == 7 and all(np.all(x >= 0) for x, _ in profiles)
    # the column at t = 0: 65 d high, its edge at r0 = H0 / 1.42 (to the profile spacing, 1.5 d); then the reference's fronts,
    # x_f / H0 at t = 1 ... 6 T (config/reference/lagree2011/README.md, to the 0.01 H0 of the profiles' grain noise)
    x0, h0 = profiles[0]
    assert np.median(h0[x0 < 0.2]) == pytest.approx(H0, rel=0.02)
    assert front(x0, h0, H0) == pytest.approx(H0 / 1.42, abs=1.5 * D)
    fronts = [front(x, h, H0) / H0 for x, h in profiles[1:]]
    assert fronts == pytest.approx([1.10, 2.02, 2.51, 2.90, 3.09, 3.28], abs=0.01)


def test_the_front_is_the_outermost_point_at_least_one_hundredth_of_h0_thick():
    from study.validation import front

    x = np.linspace(0.0, 1.0, 101)
    h = np.where(x < 0.5, 0.1, 0.002)            # a film of 0.002 m beyond 0.5 m: below 0.01 h0 = 0.00324 m
    h[80] = 0.004                                # an isolated grain pile counts
    assert front(x, h, H0) == pytest.approx(0.80)
    assert np.isnan(front(x, np.zeros_like(x), H0))


def test_each_case_runs_on_each_mesh_with_snapshots_at_the_reference_times():
    from study.validation import time_unit, validation_runs

    runs, cases = validation_runs(load_yaml(os.path.join(ROOT, "config", "config.yaml"))["validation"])
    assert list(cases) == ["lagree2011_a142", "lagree2011_a142_total_floor"]
    assert cases["lagree2011_a142"]["runs"] == ["validation_lagree2011_a142_0", "validation_lagree2011_a142_1"]
    fine = runs["validation_lagree2011_a142_total_floor_1"]
    assert (fine.h_min, fine.rheology.viscosity_floor, fine.bed, fine.mu_w, fine.gate) == (0.0065, "total",
                                                                                          "adherence", 0.0, False)
    T = time_unit(fine)
    assert T == pytest.approx(0.18174, rel=1e-4)
    assert fine.snapshot_times == pytest.approx([k * T for k in range(1, 7)], rel=1e-12)   # 7 T = t_max


@pytest.mark.parametrize("section, key", [
    ({}, "validation"),
    ({"a": {"length_unit": 0.005, "scenario": {}, "meshes": [{}]}}, "reference"),
    ({"a": {"reference": CD, "length_unit": 0.005, "scenario": {}, "meshes": []}}, "meshes"),
    ({"a": {"reference": "no/such/file.dat", "length_unit": 0.005, "scenario": {}, "meshes": [{}]}}, "reference"),
    ({"a": {"reference": CD, "length_unit": 0.005, "scenario": {"h_min": -1.0}, "meshes": [{}]}}, "h_min"),
])
def test_a_bad_validation_section_is_refused_naming_the_key(section, key):
    from study.validation import validation_runs

    with pytest.raises(ParameterError, match=key):
        validation_runs(section)

"""study.selection: the figure families of the report pick up scenarios by their physics."""
import os

import pytest
import yaml

from solver.collapse.config import scenarios_from_config

pytestmark = pytest.mark.unit

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def load(name):
    with open(os.path.join(ROOT, "config", name)) as fh:
        return yaml.safe_load(fh)


def test_families_pick_up_a_new_scenario_without_code_changes():
    from study.report import FAMILIES
    from study.selection import family, matching
    config = load("config.yaml")
    title, wanted, vary = FAMILIES[0]
    names = [s.name for s in family(scenarios_from_config(config), vary, **wanted)]
    assert names == ["mu_i_theta0", "eta1_theta0", "eta0p1_theta0", "eta10_theta0"]
    config["scenarios"]["eta0p5_theta0_fine"] = {"law": "constant", "eta": 0.5, "h_min": 0.002}
    scenarios = scenarios_from_config(config)
    assert "eta0p5_theta0_fine" in [s.name for s in family(scenarios, vary, **wanted)]
    # a run of the same physics on another mesh is found by physics, after the first in config order
    config["scenarios"]["eta1_theta0_coarse"] = {"law": "constant", "eta": 1.0, "h_min": 0.01, "h_max": 0.02}
    found = matching(scenarios_from_config(config), law="constant", eta=1.0)
    assert [s.name for s in found] == ["eta1_theta0", "eta1_theta0_coarse"]
    bed = [s.name for s in family(scenarios, FAMILIES[4][2], **FAMILIES[4][1])]
    assert set(bed) == {"eta1_theta0", "eta1_theta0_nogate", "eta1_theta0_nogate_adherence", "eta1_theta0_mub4p8"}

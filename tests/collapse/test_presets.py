"""Named presets of the numerics (solver/collapse/presets.py): the key ``numerics`` selects one; an entry's own
values win; every value is recorded, so a scenario read back from its record is the same scenario."""
import json

import pytest

from solver.collapse.config import check_config, scenario_from_json
from solver.collapse.presets import PRESET_KEYS, presets
from solver.collapse.scenario import Scenario
from solver.errors import ParameterError

pytestmark = pytest.mark.unit

#: The paper's scheme, as Section 3 and Appendix 7.2 describe it (increment_tol: ours; the paper says "small enough").
PAPER = dict(multiplier_points="vertices", stopping="increments", min_iterations=60, augmentation="uniform",
             r=100.0, friction_augmentation="volume", accelerator="none", pressure_relaxation=1.0,
             dt_control="fixed", dt=1e-3, increment_tol=1e-3)


def values(scenario, keys):
    entries = scenario.as_dict()
    return {key: entries[key] for key in keys}


def test_the_paper_preset_sets_the_papers_scheme_and_default_the_scenario_defaults():
    assert values(Scenario(numerics="paper"), PAPER) == PAPER
    assert values(Scenario(numerics="default"), PRESET_KEYS) == values(Scenario(), PRESET_KEYS)
    assert set(presets(Scenario.defaults())["default"]) == set(PRESET_KEYS) == set(PAPER)


def test_an_entrys_own_value_wins_over_its_preset_and_the_record_reads_back():
    scenario = Scenario(numerics="paper", min_iterations=100, law="constant")
    assert (scenario.min_iterations, scenario.stopping) == (100, "increments")
    assert Scenario.from_dict(scenario.as_dict()) == scenario
    assert scenario_from_json(json.dumps(scenario.as_dict())) == scenario
    assert scenario.as_dict()["numerics"] == "paper"


def test_replace_keeps_the_values_and_a_new_preset_gives_its_own():
    scenario = Scenario(numerics="paper", min_iterations=100)
    assert scenario.replace(t_max=1.0).min_iterations == 100                  # other changes keep the values
    back = scenario.replace(numerics="default")
    assert values(back, PRESET_KEYS) == values(Scenario(), PRESET_KEYS)
    assert values(Scenario().replace(numerics="paper"), PAPER) == PAPER


def test_a_config_selects_a_preset_in_its_defaults_or_per_scenario():
    scenarios = check_config({"defaults": {"numerics": "paper"},
                              "scenarios": {"a": {}, "b": {"numerics": "default"}, "c": {"min_iterations": 80}}})
    assert scenarios["a"].stopping == "increments" and scenarios["b"].stopping == "residuals"
    assert (scenarios["c"].min_iterations, scenarios["c"].multiplier_points) == (80, "vertices")


def test_an_unknown_preset_is_refused_naming_it():
    with pytest.raises(ParameterError, match=r"numerics = 'fast': must be one of \('default', 'paper'\)"):
        Scenario(numerics="fast")

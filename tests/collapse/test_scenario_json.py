"""The settings a rule hands to its script (``--scenario-json``) pass the one check a YAML config entry passes."""
import copy
import json
import math
import os

import pytest
import yaml

from solver.errors import ParameterError
from solver.collapse.config import check_config, scenario_from_json
from study.hard_cases import hard_case_runs
from study.sweeps import sweep_runs

pytestmark = pytest.mark.unit

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

#: scenario entries a config file refuses; the same entries as JSON must be refused with the same value and rule
BAD_ENTRIES = [
    {"dt": 0},
    {"dt": math.nan},
    {"eta": math.inf, "law": "mu_i"},                 # a key the law does not use
    {"snapshot_times": [0.1, math.nan]},
    {"t_max": 1.0e9},
    {"theta": 95.0},
    {"law": "bingham"},
    {"etta": 1.0},
    {"dt": "1e-3x"},
    {"remesh_every": 2.5},
    {"gate": "yes"},
    {"mu_2": 0.1},                                      # the rules between keys (mu_2 >= mu_s)
    {"h_min": 0.02, "h_max": 0.01},
    {"snapshot_times": [3.0]},
]


@pytest.mark.parametrize("entries", BAD_ENTRIES, ids=[json.dumps(e) for e in BAD_ENTRIES])
def test_a_hand_edited_json_is_refused_as_the_yaml_entry_is(entries):
    with pytest.raises(ParameterError) as from_yaml:
        check_config({"scenarios": {"s": copy.deepcopy(entries)}}, source="c.yaml")
    with pytest.raises(ParameterError) as from_json:
        scenario_from_json(json.dumps({"name": "s", **entries}))
    assert (repr(from_json.value.value), from_json.value.rule) == (repr(from_yaml.value.value), from_yaml.value.rule)
    message = str(from_json.value)
    assert message.startswith("--scenario-json") and len(message.splitlines()) == 1 and "$defs" not in message


@pytest.mark.parametrize("name", ["a/b", "a b", "1st", "", "../x"])
def test_a_run_name_that_is_not_a_folder_name_is_refused(name):
    with pytest.raises(ParameterError, match="does not match") as err:
        scenario_from_json(json.dumps({"name": name}))
    assert str(err.value).startswith("--scenario-json: name = ")


@pytest.mark.parametrize("text, words", [
    ("{not json", "--scenario-json = '{not json': not valid JSON"),
    ("[1, 2]", "--scenario-json = [1, 2]: must be a JSON mapping of scenario keys"),
    ('{"dt": "1e-3"}', None),                          # an exponent string is a number, as in a YAML file
])
def test_json_that_is_not_a_mapping_is_refused_and_exponent_strings_are_numbers(text, words):
    if words is None:
        assert scenario_from_json(text).dt == 1e-3
    else:
        with pytest.raises(ParameterError) as err:
            scenario_from_json(text)
        assert str(err.value).startswith(words)


@pytest.mark.parametrize("name", ["config.yaml", "quick.yaml"])
def test_every_run_the_pipeline_hands_to_a_script_passes_and_is_the_same_run(name):
    with open(os.path.join(ROOT, "config", name)) as fh:
        config = yaml.safe_load(fh)
    runs = dict(check_config(config, source=name, study=True))
    runs.update(sweep_runs(config["speed_vs_error"])[0])
    runs.update(hard_case_runs(config["hard_cases"])[0])
    assert any("-" in run for run in runs)             # derived run names (h6p6mm-20mm) are run names
    for run, scenario in runs.items():
        assert scenario_from_json(json.dumps(scenario.as_dict(), sort_keys=True)) == scenario, run

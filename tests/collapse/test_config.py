"""The study configuration: schema, defaults, and the message of every kind of bad entry."""
import copy
import os

import pytest
import yaml
from snakemake.utils import validate

from solver.errors import ParameterError
from solver.collapse.scenario import Scenario
from solver.collapse.config import scenarios_from_config

pytestmark = pytest.mark.unit

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCHEMA = os.path.join(ROOT, "config", "schema.yaml")


def load(name):
    with open(os.path.join(ROOT, "config", name)) as fh:
        return yaml.safe_load(fh)


def scenario_schema():
    with open(SCHEMA) as fh:
        return yaml.safe_load(fh)["$defs"]["scenario"]["properties"]


def test_schema_documents_every_scenario_key_with_the_code_default():
    properties = scenario_schema()
    defaults = {k: v for k, v in Scenario.defaults().items() if k != "name"}
    assert set(properties) == set(defaults)
    for name, expected in defaults.items():
        assert properties[name]["default"] == expected, name
        assert properties[name].get("description"), name


@pytest.mark.parametrize("name", ["config.yaml", "quick.yaml"])
def test_shipped_configs_are_valid(name):
    config = load(name)
    validate(copy.deepcopy(config), SCHEMA, set_default=False)
    scenarios = scenarios_from_config(config)
    assert len(scenarios) >= 3


def test_full_config_has_the_paper_scenarios():
    s = scenarios_from_config(load("config.yaml"))
    assert {(v.law, v.eta if v.law == "constant" else None) for v in s.values() if v.theta == 0 and v.gate
            and v.mu_b == 0.48 and v.mu_w == 0.18} == {("mu_i", None), ("constant", 1.0), ("constant", 0.1),
                                                       ("constant", 10.0)}
    assert {v.law for v in s.values() if v.theta == 16 and v.gate} == {"mu_i", "constant"}
    assert {(v.theta, v.gate) for v in s.values() if v.law == "constant" and v.eta == 1.0 and v.bed == "coulomb"
            and v.mu_b == 0.48 and v.mu_w == 0.18} == {(0, True), (0, False), (16, True), (16, False)}
    assert any(v.bed == "adherence" and not v.gate for v in s.values())
    assert any(v.mu_b == 4.8 and v.gate for v in s.values())
    assert any(v.mu_w == pytest.approx(0.477, abs=1e-3) for v in s.values())


# (where, key, value, words of the message): each breaks one rule of the schema
SCHEMA_CASES = [
    ("scenario", "dt", 0.0, "less than or equal to the minimum of 0"),
    ("scenario", "dt", "fast", "is not of type 'number'"),
    ("scenario", "rho", -1550.0, "less than or equal to the minimum of 0"),
    ("scenario", "theta", 95.0, "greater than or equal to the maximum of 90"),
    ("scenario", "h0", -0.14, "less than or equal to the minimum of 0"),
    ("scenario", "law", "bingham", "is not one of ['constant', 'mu_i']"),
    ("scenario", "gate", "yes", "is not of type 'boolean'"),
    ("scenario", "max_iterations", 10.5, "is not of type 'integer'"),
    ("scenario", "snapshot_times", [0.1, -0.2], "less than or equal to the minimum of 0"),
    ("scenario", "eta_min", 0.0, "less than or equal to the minimum of 0"),
    ("scenario", "viscosity", 1.0, "Additional properties are not allowed ('viscosity' was unexpected)"),
    ("defaults", "mu_b", -0.1, "less than the minimum of 0"),
]


@pytest.mark.parametrize("where,key,value,words", SCHEMA_CASES, ids=[f"{c[0]}-{c[1]}" for c in SCHEMA_CASES])
def test_schema_names_scenario_key_and_rule(where, key, value, words):
    config = load("quick.yaml")
    if where == "scenario":
        config["scenarios"]["mu_i_theta0"][key] = value
        instance = "['scenarios']['mu_i_theta0']"
    else:
        config["defaults"][key] = value
        instance = "['defaults']"
    with pytest.raises(Exception) as err:
        validate(config, SCHEMA, set_default=False)
    message = str(err.value)
    assert words in message
    assert instance in message
    if "Additional properties" not in words:
        assert f"{instance}['{key}']" in message


def test_schema_rejects_bad_scenario_names_and_empty_lists():
    config = load("quick.yaml")
    config["scenarios"]["1st"] = {}
    with pytest.raises(Exception, match="does not match"):
        validate(config, SCHEMA, set_default=False)
    config = load("quick.yaml")
    config["scenarios"] = {}
    with pytest.raises(Exception, match="should be non-empty|does not have enough properties"):
        validate(config, SCHEMA, set_default=False)


# rules between keys, checked by solver.collapse.scenario when the workflow loads the config
CROSS_CASES = [
    ({"h_min": 0.02, "h_max": 0.01}, "h_max", "must be >= h_min"),
    ({"mu_s": 0.8, "mu_2": 0.7}, "mu_2", "must be >= mu_s"),
    ({"t_max": 0.5, "snapshot_times": [0.2, 0.9]}, "snapshot_times", "every time must be in (0, t_max = 0.5 s]"),
    ({"r0": 0.2, "bed_length": 0.15}, "bed_length", "must exceed r0"),
    ({"min_iterations": 50, "max_iterations": 10}, "min_iterations", "must be an integer in [1, max_iterations]"),
    ({"h_min": 0.05, "h_max": 0.05}, "h_min", "must resolve the column"),
]


@pytest.mark.parametrize("entries,key,words", CROSS_CASES, ids=[c[1] for c in CROSS_CASES])
def test_rules_between_keys_name_scenario_key_and_rule(entries, key, words):
    config = load("quick.yaml")
    config["scenarios"]["mu_i_theta0"].update(entries)
    validate(copy.deepcopy(config), SCHEMA, set_default=False)   # each value alone is in range
    with pytest.raises(ParameterError) as err:
        scenarios_from_config(config, source="config")
    message = str(err.value)
    assert "scenario 'mu_i_theta0'" in message and f": {key} = " in message and words in message

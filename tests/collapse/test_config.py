"""The study configuration: schema, defaults, and the message of every kind of bad entry."""
import copy
import math
import os

import pytest
import yaml
from snakemake.utils import validate

from solver.errors import ParameterError
from solver.collapse.scenario import Scenario
from solver.collapse.config import check_config, load_config, scenarios_from_config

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


# ---- the one check of every entry point: solver.collapse.config.check_config / load_config ----

NUMERIC_KEYS = [k for k, p in scenario_schema().items() if p.get("type") in ("number", ["number", "null"])]


def test_every_numeric_key_is_tested_for_nan():
    assert {"eta", "k", "I0", "mu_2", "t_max", "size_pressure", "rho"} <= set(NUMERIC_KEYS)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("key", NUMERIC_KEYS)
@pytest.mark.parametrize("law", ["mu_i", "constant"])
def test_nan_and_infinity_are_refused_for_every_numeric_key_used_by_the_law_or_not(key, bad, law):
    config = {"scenarios": {"s": {"law": law, key: bad}}}
    with pytest.raises(ParameterError) as err:
        check_config(config, source="c.yaml")
    assert str(err.value) == (f"c.yaml: ['scenarios']['s']['{key}'] = {bad!r}: "
                              "must be a finite number (NaN and infinity are refused)")
    with pytest.raises(ParameterError) as err:                  # the API refuses them too
        Scenario(law=law, **{key: bad})
    assert err.value.key == key and "finite" in str(err.value)


def test_nan_in_a_snapshot_time_or_a_flat_config_is_refused():
    with pytest.raises(ParameterError, match=r"\['snapshot_times'\]\[1\] = nan"):
        check_config({"snapshot_times": [0.1, math.nan]}, source="c.yaml")
    with pytest.raises(ParameterError, match="snapshot_times"):
        Scenario(snapshot_times=(0.1, math.nan))


@pytest.mark.parametrize("name", ["a/b", "a b", "1st", "x-y", ""])
def test_scenario_names_that_are_not_folder_names_are_refused(name):
    with pytest.raises(ParameterError, match="does not match") as err:
        check_config({"scenarios": {name: {}}}, source="c.yaml")
    assert repr(name) in str(err.value)
    with pytest.raises(ParameterError, match="does not match"):
        check_config({"name": name, "dt": 1e-3}, source="c.yaml")


@pytest.mark.parametrize("entries, words", [
    ({"t_max": 1.0e9}, "['t_max'] = 1000000000.0: 1000000000.0 is greater than the maximum of 1000"),
    ({"dt": "1e-3x"}, "['dt'] = '1e-3x': '1e-3x' is not of type 'number'"),
    ({"etta": 1.0}, "['etta'] = 1.0: unknown key (did you mean 'eta'?)"),
    ({"viscosity": 1.0}, "['viscosity'] = 1.0: unknown key (did you mean 'viscosity_floor'?); the keys and their limits are in "
                          "config/schema.yaml"),
    ({"law": "bingham"}, "'bingham' is not one of ['constant', 'mu_i']"),
    ({"h_min": 0.02, "h_max": 0.01}, "scenario 's': h_max = 0.01: must be >= h_min"),
])
def test_a_bad_entry_gives_one_short_line(entries, words):
    with pytest.raises(ParameterError) as err:
        check_config({"scenarios": {"s": entries}}, source="c.yaml")
    message = str(err.value)
    assert words in message and message.startswith("c.yaml: ")
    assert len(message.splitlines()) == 1 and len(message) < 250 and "$defs" not in message


@pytest.mark.parametrize("text", ["dt: 1e-3", "dt: '1e-3'", "dt: 1.0e-3", "dt: 0.001"])
def test_exponent_numbers_are_numbers_in_files_and_in_snakemakes_config(tmp_path, text):
    path = tmp_path / "c.yaml"
    path.write_text(f"defaults: {{{text}}}\nscenarios: {{a: {{}}}}\n")
    assert load_config(path)["a"].dt == 1e-3
    config = {"defaults": {"dt": "1e-3"}, "scenarios": {"a": {"snapshot_times": ["5E-2"]}}}   # as yte reads it
    assert check_config(config)["a"].snapshot_times == (0.05,)
    assert config["defaults"]["dt"] == 1e-3          # changed in place, as the Snakefile's rules then read it


@pytest.mark.parametrize("name", ["config.yaml", "quick.yaml"])
def test_shipped_configs_pass_the_check_of_the_pipeline(name, capsys):
    assert check_config(load(name), source=name, study=True)
    assert capsys.readouterr().err == ""       # no two scenarios are the same


def test_the_pipeline_requires_scenarios_only_its_other_sections_have_schema_defaults():
    config = {"scenarios": {"a": {}}}
    assert set(check_config(copy.deepcopy(config))) == {"a"}
    assert set(check_config(config, study=True)) == {"a"}
    with pytest.raises(ParameterError, match="'scenarios' is a required property"):
        check_config({"verification": {"ny": 4}}, study=True)
    with open(SCHEMA) as fh:
        properties = yaml.safe_load(fh)["properties"]
    for section in ("figures", "verification", "benchmark"):      # what workflow/rules/common.smk fills in
        assert all("default" in rule for rule in properties[section]["properties"].values()), section


def test_every_schema_pattern_is_anchored_and_matched_against_the_whole_string():
    with open(SCHEMA) as fh:
        text = fh.read()
    patterns = [line.split("pattern:")[1].strip().strip('"') for line in text.splitlines() if "pattern:" in line]
    assert patterns and all(p.startswith("^") and p.endswith("$") for p in patterns)
    for name in ("abc\n", "abc\n\n", "\nabc"):
        with pytest.raises(ParameterError, match="does not match .*the whole string"):
            check_config({"scenarios": {name: {}}}, source="c.yaml")
        with pytest.raises(ParameterError, match="does not match"):
            check_config({"name": name}, source="c.yaml")
    assert set(check_config({"scenarios": {"abc": {}}}, source="c.yaml")) == {"abc"}


@pytest.mark.parametrize("count", [201, 1000, 100_000])
def test_a_long_value_is_shortened_but_the_rule_it_breaks_is_kept(count):
    times = [0.001 * (i + 1) for i in range(count)]
    with pytest.raises(ParameterError) as err:
        check_config({"scenarios": {"a": {"snapshot_times": times}}}, source="c.yaml")
    message = str(err.value)
    assert message.endswith("is too long (at most 200 items)") and f"{count} entries" in message
    assert len(message) < 200 and len(message.splitlines()) == 1


def test_identical_scenarios_are_reported_by_name(capsys):
    scenarios = check_config({"defaults": {"dt": 1e-3}, "scenarios": {"a": {}, "b": {"dt": 0.001}, "c": {"dt": 2e-3},
                                                                       "d": {"theta": 0.0}}}, source="c.yaml")
    assert set(scenarios) == {"a", "b", "c", "d"}
    assert capsys.readouterr().err == ("warning: c.yaml: scenarios 'a', 'b', 'd' are identical but for their "
                                       "names (each would be simulated)\n")


@pytest.mark.parametrize("overrides, words", [
    ({"t_max": 1e9}, "with --set: ['scenarios']['b']['t_max'] = 1000000000.0"),
    ({"eta": math.nan}, "with --set: ['scenarios']['b']['eta'] = nan"),
    ({"dt": -1}, "with --set: ['scenarios']['b']['dt'] = -1"),
])
def test_overrides_obey_the_same_rules(tmp_path, overrides, words):
    path = tmp_path / "c.yaml"
    path.write_text("scenarios: {a: {}, b: {law: constant}}\n")
    with pytest.raises(ParameterError) as err:
        load_config(path, "b", overrides)
    assert words in str(err.value)
    assert load_config(path, "b", {"dt": 5e-4})["b"].dt == 5e-4


def test_the_schema_laws_are_the_scenario_laws():
    from solver.collapse.scenario import SCENARIO_LAWS
    assert scenario_schema()["law"]["enum"] == list(SCENARIO_LAWS)
    with pytest.raises(ParameterError, match="law = 'bingham': must be one of"):
        Scenario(law="bingham")


def test_the_schema_enums_of_the_alg_keys_are_the_solvers_choices():
    """One owner per choice: each ALG key's enum in config/schema.yaml is the tuple the solver checks."""
    from solver.alg import settings
    from solver.alg.acceleration import ACCELERATORS
    owners = {"accelerator": ACCELERATORS, "factorisation": settings.FACTORISATIONS,
              "multiplier_points": settings.MULTIPLIER_POINTS, "stopping": settings.STOPPING_RULES,
              "augmentation": settings.AUGMENTATIONS, "friction_augmentation": settings.FRICTION_AUGMENTATIONS,
              "step_solver": settings.STEP_SOLVERS}
    properties = scenario_schema()
    for key, choices in owners.items():
        assert sorted(properties[key]["enum"]) == sorted(choices), key
    with pytest.raises(ParameterError, match="friction_augmentation = 'inertia'"):
        Scenario(friction_augmentation="inertia")
    with pytest.raises(ParameterError, match="unknown scenario key"):
        Scenario(warm_start="previous")


def test_every_alg_setting_is_a_scenario_key_or_set_by_the_collapse_itself():
    """A new AlgorithmSettings field must be classified: a scenario key (schema, archives) or one the collapse
    sets itself (NOT_SCENARIO_KEYS), not silently left at a default no archive records."""
    import dataclasses as dc
    from solver.alg.settings import AlgorithmSettings
    from solver.collapse.scenario import ALGORITHM_KEYS, NOT_SCENARIO_KEYS
    fields = {f.name for f in dc.fields(AlgorithmSettings)}
    assert fields == set(ALGORITHM_KEYS) | set(NOT_SCENARIO_KEYS)
    assert not set(ALGORITHM_KEYS) & set(NOT_SCENARIO_KEYS)

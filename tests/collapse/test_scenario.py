"""A bad scenario entry is refused by solver.collapse.scenario, naming its key and rule."""
import pytest

from solver.collapse.scenario import Scenario
from solver.collapse.schema import scenario_properties
from solver.errors import ParameterError


@pytest.mark.verification
@pytest.mark.parametrize("entries, key", [
    (dict(theta=95.0), "theta"),
    (dict(h0=-0.1), "h0"),
    (dict(dt=0.0), "dt"),
    (dict(h_max=0.001), "h_max"),
    (dict(bed="glue"), "bed"),
    (dict(snapshot_times=[3.0]), "snapshot_times"),
    (dict(mu_2=0.1), "mu_2"),
    (dict(gate_sped=2.3), "gate_sped"),
])
def test_bad_scenario_names_the_key(entries, key):
    with pytest.raises(ParameterError) as err:
        Scenario.from_dict(entries)
    assert err.value.key == key


BAD_SCENARIOS = [
    ({"rho": 0.0}, "rho", "must be a number > 0"),
    ({"rho": -1550.0}, "rho", "must be a number > 0"),
    ({"k": 0.0}, "k", "must be a number > 0"),               # grain size: k = d sqrt(rho_s)
    ({"k": -0.035}, "k", "must be a number > 0"),
    ({"law": "constant", "eta": 0.0}, "eta", "must be a number > 0"),
    ({"law": "constant", "eta": -1.0}, "eta", "must be a number > 0"),
    ({"eta_min": 0.0}, "eta_min", "must be a number > 0"),
    ({"dt": 0.0}, "dt", "must be a number > 0"),
    ({"dt": -1e-3}, "dt", "must be a number > 0"),
    ({"mu_2": 0.4}, "mu_2", "must be >= mu_s = 0.48 (eq. 11)"),
    ({"theta": 90.0}, "theta", "must be a number >= 0 and < 90"),            # the schema's rule, as in a config
    ({"theta": 120.0}, "theta", "must be a number >= 0 and < 90"),
    ({"theta": -45.0}, "theta", "must be a number >= 0 and < 90"),
    ({"h0": -0.14}, "h0", "must be a number > 0"),
    ({"r0": -0.2}, "r0", "must be a number > 0"),
    ({"t_max": 0.5, "snapshot_times": [0.2, 0.9]}, "snapshot_times", "every time must be in (0, t_max = 0.5 s]"),
    ({"viscosity": 1.0}, "viscosity", "unknown scenario key"),
    ({"rho": "1550"}, "rho", "must be a number"),
    ({"dt": True}, "dt", "must be a number"),
    ({"gate": "yes"}, "gate", "must be true or false"),
    ({"min_iterations": 20.5}, "min_iterations", "must be an integer"),
    ({"max_iterations": True}, "max_iterations", "must be an integer"),
    ({"law": None}, "law", "must be a string"),
    ({"snapshot_times": 0.5}, "snapshot_times", "must be a list of numbers"),
    ({"snapshot_times": ["early"]}, "snapshot_times", "must be a list of numbers"),
    ({"size_pressure": "high"}, "size_pressure", "must be a number or null"),
]


@pytest.mark.unit
@pytest.mark.parametrize("entries, key, rule", BAD_SCENARIOS, ids=[f"{c[1]}={list(c[0].values())[-1]!r}"
                                                                   for c in BAD_SCENARIOS])
def test_the_api_rejects_a_bad_value_naming_key_and_rule(entries, key, rule):
    with pytest.raises(ParameterError) as err:
        Scenario.from_dict(entries)
    assert err.value.key == key and rule in str(err.value)


def _breaking_values(rule):
    """Values that break the schema rule of one key: past each limit, outside the enum, over maxItems."""
    values = []
    for limit, step in (("minimum", -1e-3), ("exclusiveMinimum", 0.0), ("maximum", 1e-3), ("exclusiveMaximum", 0.0)):
        if limit in rule:
            values.append(rule[limit] + step)
    if "enum" in rule:
        values.append("not-" + str(rule["enum"][0]))
    if "maxItems" in rule:
        values.append([1e-3] * (rule["maxItems"] + 1))
    return values


SCHEMA_BREAKS = [(key, value) for key, rule in sorted(scenario_properties().items()) for value in _breaking_values(rule)]


@pytest.mark.unit
@pytest.mark.parametrize("key, value", SCHEMA_BREAKS, ids=[f"{k}={v!r}"[:40] for k, v in SCHEMA_BREAKS])
def test_a_scenario_built_in_python_obeys_every_rule_of_a_config_entry(key, value):
    """One set of rules: each value the schema refuses in a config is refused by Scenario(...) too, naming the key."""
    from solver.collapse.config import check_config

    with pytest.raises(ParameterError) as in_config:
        check_config({"scenarios": {"s": {key: value}}}, source="c.yaml")
    assert f"['{key}']" in str(in_config.value)
    with pytest.raises(ParameterError) as built:
        Scenario(**{key: value})
    assert built.value.key == key and str(built.value).startswith(f"{key} = ")


@pytest.mark.unit
def test_snapshot_times_are_checked_in_linear_time_with_the_cap_of_the_schema():
    import time

    start = time.perf_counter()
    with pytest.raises(ParameterError) as err:
        Scenario(snapshot_times=[1e-5 * (i + 1) for i in range(100_000)])
    assert time.perf_counter() - start < 1.0
    assert str(err.value) == ("snapshot_times = 'list of 100000 entries': "
                              "must be a list of at most 200 numbers > 0")
    times = [0.01 * (i + 1) for i in range(200)]
    assert Scenario(snapshot_times=times[::-1]).snapshot_times == tuple(times)
    with pytest.raises(ParameterError, match=r"'list of 200 entries': every time must be in \(0, t_max = 1.5 s\]"):
        Scenario(snapshot_times=times, t_max=1.5)


"""A bad scenario entry is refused by solver.collapse.scenario, naming its key and rule."""
import pytest

from solver.collapse.scenario import Scenario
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
    ({"theta": 90.0}, "theta", "slope angle must be in (-90, 90) degrees"),
    ({"theta": 120.0}, "theta", "slope angle must be in (-90, 90) degrees"),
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

"""The input checks of AlgorithmSettings."""
import pytest

from solver.alg.settings import AlgorithmSettings
from solver.errors import ParameterError


@pytest.mark.unit
@pytest.mark.parametrize("key, value, rule", [("pressure_relaxation", 0.0, "must be in (0, 1]"),
                                              ("normal_stress_relaxation", 0.0, "must be in (0, 1]"),
                                              ("normal_stress_relaxation", 1.5, "must be in (0, 1]"),
                                              ("normal_stress_relaxation", "0.3", "must be a number"),
                                              ("max_iterations", True, "must be an integer")])
def test_the_algorithm_settings_reject_a_relaxation_outside_zero_one(key, value, rule):
    with pytest.raises(ParameterError) as err:
        AlgorithmSettings(**{key: value})
    assert err.value.key == key and rule in str(err.value)

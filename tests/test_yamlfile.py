"""The YAML reader of config files and --set values: exponent floats are numbers; errors name file and line."""
import math

import pytest

from solver.errors import ParameterError
from solver.yamlfile import load_yaml, numbers_from_strings, parse_value

pytestmark = pytest.mark.unit


@pytest.mark.parametrize("text, value", [
    ("1e-3", 1e-3), ("5E4", 5e4), ("1.0e9", 1e9), ("1.0e+9", 1e9), ("-2.5e-3", -2.5e-3), ("+1e+2", 100.0),
    (".5e1", 5.0), ("5e-4", 5e-4), ("1_000e3", 1e6),
    # unchanged: YAML 1.1's own numbers and strings that are not numbers
    ("0.5", 0.5), ("10", 10), (".inf", math.inf), ("1e3x", "1e3x"), ("e5", "e5"), ("'1e-3'", "1e-3"),
    ("mu_i", "mu_i"), ("[1e-3, 0.5]", [1e-3, 0.5]),
])
def test_exponent_floats_are_numbers(text, value):
    parsed = parse_value(text)
    assert parsed == value and type(parsed) is type(value)


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n", "---\n# nothing\n"])
def test_an_empty_or_comment_only_file_is_refused_naming_it(tmp_path, text):
    path = tmp_path / "empty.yaml"
    path.write_text(text)
    with pytest.raises(ParameterError, match="empty or has only comments") as err:
        load_yaml(path)
    assert str(path) in str(err.value)
    assert load_yaml(path, allow_empty=True) == {}


@pytest.mark.parametrize("text, line, column", [
    ("scenarios: {a: {dt: 1e-3}\n  b: 3}\n", 2, 3),
    ("dt: 1e-3\n t_max: 2\n", 2, 7),
    ("defaults:\n  dt: [1, 2\n", 3, 1),
    ("a: 1\n\tb: 2\n", 2, 1),
])
def test_a_syntax_error_names_file_line_and_column(tmp_path, text, line, column):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ParameterError, match="not valid YAML") as err:
        load_yaml(path)
    assert f"{path}, line {line}, column {column}" in str(err.value)
    assert len(str(err.value).splitlines()) == 1


def test_numbers_from_strings_converts_nested_exponent_strings_only():
    data = {"a": "1e-3", "b": ["5E4", "x", {"c": "1.0e9"}], "d": "0.5", "e": "mu_i"}
    assert numbers_from_strings(data) == {"a": 1e-3, "b": [5e4, "x", {"c": 1e9}], "d": "0.5", "e": "mu_i"}

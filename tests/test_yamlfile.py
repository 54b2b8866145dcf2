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


def alias_bomb(levels=9, width=9):
    """The "billion laughs": each level a list of ``width`` aliases of the one before (under 600 bytes)."""
    lines = ["a0: &a0 [" + ", ".join(['"lol"'] * width) + "]"]
    lines += [f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "\n".join(lines) + "\nscenarios: {x: {}}\n"


def test_an_alias_bomb_is_refused_in_under_a_second_naming_file_line_and_rule(tmp_path):
    import time
    path = tmp_path / "bomb.yaml"
    path.write_text(alias_bomb())
    assert path.stat().st_size < 600
    start = time.perf_counter()
    with pytest.raises(ParameterError, match="aliases expand the file by more than 10000 values") as err:
        load_yaml(path)
    assert time.perf_counter() - start < 1.0
    assert f"{path}, line " in str(err.value) and len(str(err.value).splitlines()) == 1


def test_a_few_aliases_and_merge_keys_are_read_as_before(tmp_path):
    path = tmp_path / "a.yaml"
    path.write_text("base: &b {dt: 1.0e-3, law: mu_i}\nscenarios:\n  a: {<<: *b, law: constant}\n  b: *b\n")
    data = load_yaml(path)
    assert data["scenarios"] == {"a": {"dt": 1e-3, "law": "constant"}, "b": {"dt": 1e-3, "law": "mu_i"}}
    path.write_text(alias_bomb(levels=3, width=9))          # 9^3 values: a large file, not a bomb
    assert len(load_yaml(path)["a2"]) == 9


@pytest.mark.parametrize("text, key, first, second", [
    ("dt: 1\nt_max: 2\ndt: 3\n", "dt", 1, 3),
    ("scenarios:\n  a: {}\n  b: {}\n  a: {dt: 1.0e-3}\n", "a", 2, 4),          # a scenario name given twice
    ("scenarios:\n  a: {dt: 1, law: mu_i,\n      dt: 2}\n", "dt", 2, 3),
    ("yes: 1\ntrue: 2\n", True, 1, 2),                                       # equal once read
])
def test_a_key_given_twice_is_refused_with_both_lines(tmp_path, text, key, first, second):
    path = tmp_path / "dup.yaml"
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        load_yaml(path)
    assert str(err.value) == (f"{path}, line {second} = {key!r}: key given twice in one mapping (first on line "
                              f"{first}): each key is given once (YAML would keep the last one silently)")
    with pytest.raises(Exception, match="key given twice"):          # a --set value too
        parse_value("{a: 1, a: 2}")


@pytest.mark.parametrize("content, words", [
    ("scenarios: {a: {}}\n".encode("utf-16"), "byte 0 (line 1) = b'\\xff\\xfes\\x00': UTF-16 text"),
    (b"scenarios:\n  a: {law: caf\xe9}\n", "byte 25 (line 2) = b'\\xe9}\\n': not UTF-8 text"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "byte 0 (line 1) = b'\\x89PNG': not UTF-8 text"),
    (b"a: 1\nb: \x00\n", "line 2 = '\\x00': not YAML text"),
    (b"a: " + b"[" * 5000 + b"]" * 5000, "nested too deeply"),
])
def test_bytes_that_are_not_yaml_text_are_refused_in_one_line(tmp_path, content, words):
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    with pytest.raises(ParameterError) as err:
        load_yaml(path)
    assert str(err.value).startswith(str(path)) and words in str(err.value), str(err.value)
    assert len(str(err.value).splitlines()) == 1


def test_a_recursive_alias_is_refused(tmp_path):
    path = tmp_path / "cycle.yaml"
    path.write_text("scenarios: {a: {}}\nloop: &x [1, *x]\n")
    with pytest.raises(ParameterError, match="line 2 = .*refers to a value that contains it"):
        load_yaml(path)


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.yaml"
    path.write_bytes("\ufeffscenarios: {a: {}}\n".encode("utf-8"))
    assert load_yaml(path) == {"scenarios": {"a": {}}}

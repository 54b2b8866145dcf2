"""Refusal corpus: bad config files and scenario settings, through ``python -m solver run`` (solver.cli.main),
``workflow/scripts/mesh_column.py`` (its main) and ``load_config``.

Each case: exit status 2 (or a :class:`ParameterError`), a message of at
most three lines naming the file (or the argument) and the key, and nothing
under the output names.  The bytes of a file, its duplicate keys and its
aliases are refused as it is read (solver/yamlfile.py), its values by the
schema and the rules between keys (solver/collapse/config.py).
"""
import functools
import json

import pytest

from refusal_corpus import refused_call, refused_main, script_main
from solver.cli import main as cli_main
from solver.collapse.config import load_config, scenario_from_json
from solver.errors import ParameterError

pytestmark = pytest.mark.unit

GOOD = "scenarios:\n  a: {law: constant}\n"


def alias_bomb():
    """A 'billion laughs' of 9 levels of 9 aliases: about 500 bytes, 9^9 values once expanded."""
    lines = ["l0: &l0 [" + ", ".join(['"lol"'] * 9) + "]"]
    lines += [f"l{i}: &l{i} [" + ",".join([f"*l{i - 1}"] * 9) + "]" for i in range(1, 9)]
    return "scenarios: {a: {}}\n" + "\n".join(lines) + "\n"


#: case -> (file content: str, bytes, or None for no file; extra arguments; words the message names besides the file)
FILES = {
    "missing file": (None, [], ["No such file"]),
    "empty file": ("", [], ["empty or has only comments"]),
    "comment-only file": ("# nothing here\n", [], ["empty or has only comments"]),
    "list at top level": ("- a\n- b\n", [], ["a config must be a mapping"]),
    "number at top level": ("42\n", [], ["a config must be a mapping"]),
    "syntax error": ("scenarios: {a: {dt: 1e-3}\n  b: 3}\n", [], ["line 2, column 3", "not valid YAML"]),
    "tab indentation": ("scenarios:\n\ta: {}\n", [], ["line 2", "not valid YAML"]),
    "UTF-16 file": ("scenarios: {a: {}}\n".encode("utf-16"), [], ["byte 0", "UTF-16"]),
    "Latin-1 byte": (b"scenarios:\n  a: {law: caf\xe9}\n", [], ["byte 25 (line 2)", "not UTF-8"]),
    "binary file": (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00", [], ["byte 0", "not UTF-8"]),
    "NUL character": (b"scenarios:\n  a: {}\nx: \x00\n", [], ["line 3", "not YAML text"]),
    "deep nesting": ("a: " + "[" * 5000 + "]" * 5000 + "\n", [], ["nested too deeply"]),
    "duplicate key": ("scenarios:\n  a: {dt: 1.0e-3,\n      dt: 2.0e-3}\n", [],
                      ["line 3", "'dt'", "first on line 2"]),
    "duplicate scenario name": ("scenarios:\n  a: {}\n  b: {}\n  a: {law: constant}\n", ["--scenario", "a"],
                                ["line 4", "'a'", "first on line 2"]),
    "alias bomb": (alias_bomb(), [], ["line ", "alias bomb"]),
    "recursive alias": ("scenarios: {a: {}}\nloop: &x [1, *x]\n", [], ["line 2", "contains it"]),
    "name with a trailing newline": ('scenarios:\n  "abc\\n": {}\n', [], ["'abc\\n'", "the whole string"]),
    "name with a slash": ("scenarios:\n  a/b: {}\n", [], ["'a/b'", "does not match"]),
    "201 snapshot times": ("scenarios:\n  a: {snapshot_times: [" + ", ".join(f"{0.001 * (i + 1):.3f}"
                                                                          for i in range(201)) + "]}\n",
                           [], ["snapshot_times", "is too long (at most 200 items)"]),
    "unknown key with a suggestion": ("scenarios:\n  a: {etta: 1.0}\n", [], ["'etta'", "did you mean 'eta'?"]),
    "a retired key": ("scenarios:\n  a: {tol: 1.0e-3}\n", [], ["'tol'", "split by meaning", "residual_tol"]),
    "a tolerance its stopping rule does not use": ("scenarios:\n  a: {numerics: paper, residual_tol: 1.0e-4}\n", [],
                                                    ["residual_tol = 0.0001", "unused by stopping = 'increments'"]),
    "unknown section": ("scenarios: {a: {}}\nfigure: {dpi: 100}\n", [], ["'figure'", "did you mean 'figures'?"]),
    "NaN": ("scenarios:\n  a: {eta: .nan}\n", [], ["'eta'", "nan", "must be a finite number"]),
    "infinity": ("defaults: {t_max: .inf}\nscenarios: {a: {}}\n", [], ["'t_max'", "inf"]),
    "wrong type": ("scenarios:\n  a: {dt: fast}\n", [], ["'dt'", "'fast' is not of type 'number'"]),
    "boolean for a number": ("scenarios:\n  a: {dt: true}\n", [], ["'dt'", "True"]),
    "negative time step": ("scenarios:\n  a: {dt: -1.0e-3}\n", [], ["'dt'", "minimum"]),
    "unknown law": ("scenarios:\n  a: {law: bingham}\n", [], ["'law'", "'bingham' is not one of"]),
    "rule between keys": ("scenarios:\n  a: {h_min: 0.02, h_max: 0.01}\n", [], ["scenario 'a'", "h_max",
                                                                                 "must be >= h_min"]),
    "scenario not a mapping": ("scenarios:\n  a: 3\n", [], ["'a'", "3"]),
    "no scenarios": ("scenarios: {}\n", [], ["scenarios", "non-empty"]),
    "unknown scenario": (GOOD, ["--scenario", "nope"], ["--scenario", "'nope'", "known: a"]),
    "--set duplicate key": (GOOD, ["--set", "snapshot_times={a: 1, a: 2}"], ["--set snapshot_times",
                                                                            "key given twice"]),
    "--set NaN": (GOOD, ["--set", "eta=.nan"], ["with --set", "'eta'", "nan"]),
    "--set unknown key": (GOOD, ["--set", "etta=1.0"], ["with --set", "'etta'", "did you mean 'eta'?"]),
}


def write(tmp_path, content):
    path = tmp_path / "config.yaml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    return path


#: cases where the fault is in an argument's own text, not in the file: the message names the argument
ARGUMENT_AT_FAULT = {"--set duplicate key"}


@pytest.mark.parametrize("case", list(FILES))
def test_the_command_line_refuses_a_bad_config_in_a_line(tmp_path, case):
    content, extra, words = FILES[case]
    path = write(tmp_path, content)
    out, checkpoint = tmp_path / "out", tmp_path / "run.ckpt"
    names = words if case in ARGUMENT_AT_FAULT else [str(path), *words]
    refused_main(cli_main, ["run", str(path), *extra, "--out", str(out), "--checkpoint", str(checkpoint)],
                 names, outputs=[out, checkpoint])


def test_a_folder_given_as_config_is_refused_naming_it(tmp_path):
    out = tmp_path / "out"
    refused_main(cli_main, ["run", str(tmp_path), "--out", str(out)], [str(tmp_path), "directory"], outputs=[out])


def test_a_device_given_as_config_is_refused_unread(tmp_path):
    refused_main(cli_main, ["list", "/dev/zero"], ["/dev/zero", "too large for a config file"])


@pytest.mark.parametrize("case", ["UTF-16 file", "duplicate key", "alias bomb", "name with a trailing newline",
                                  "201 snapshot times", "NaN"])
def test_load_config_refuses_the_same_files(tmp_path, case):
    content, _, words = FILES[case]
    path = write(tmp_path, content)
    refused_call(lambda: load_config(path), ParameterError, [str(path), *words])


@functools.lru_cache(maxsize=None)
def mesh_column():
    return script_main("mesh_column")


#: case -> (--scenario-json text, words the message names)
JSON = {
    "duplicate key": ('{"dt": 0.001,\n "h_min": 0.01, "dt": 0.002}', ["line 2, column 17", "'dt'",
                                                                       "first on line 1, column 2"]),
    "nested duplicate": ('{"snapshot_times": [0.1], "name": "a", "name": "b"}', ["'name'", "key given twice"]),
    "not JSON": ("{dt: 0.001}", ["not valid JSON"]),
    "a list": ("[1, 2]", ["must be a JSON mapping"]),
    "deep nesting": ("[" * 100_000, ["nested too deeply"]),
    "name with a trailing newline": (json.dumps({"name": "abc\n"}), ["name", "the whole string"]),
    "NaN": ('{"eta": NaN}', ["'eta'", "nan"]),
    "201 snapshot times": (json.dumps({"snapshot_times": [0.001 * (i + 1) for i in range(201)]}),
                           ["snapshot_times", "is too long (at most 200 items)"]),
}


@pytest.mark.parametrize("case", list(JSON))
def test_mesh_column_refuses_bad_scenario_json_in_a_line(tmp_path, case):
    text, words = JSON[case]
    out = tmp_path / "mesh.msh"
    refused_main(mesh_column(), ["--scenario-json", text, "--out", str(out)], ["--scenario-json", *words],
                 outputs=[out])
    refused_call(lambda: scenario_from_json(text), ParameterError, ["--scenario-json", *words])


@pytest.mark.parametrize("case", ["Latin-1 byte", "duplicate scenario name", "alias bomb", "unknown scenario"])
def test_mesh_column_refuses_a_bad_config_file_in_a_line(tmp_path, case):
    content, extra, words = FILES[case]
    path = write(tmp_path, content)
    out = tmp_path / "mesh.msh"
    refused_main(mesh_column(), ["--config", str(path), *(extra or ["--scenario", "a"]), "--out", str(out)],
                 [str(path), *words], outputs=[out])

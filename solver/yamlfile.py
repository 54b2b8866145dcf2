"""YAML of config files and ``--set`` values: exponent floats are numbers, errors name the file and the line.

PyYAML follows YAML 1.1, where a float needs a dot and a signed exponent
(``1.0e-3``): ``1e-3``, ``5E4`` or ``1.0e9`` are read as strings.
:class:`ConfigLoader` (a ``yaml.SafeLoader``) also reads those as floats,
as YAML 1.2 and JSON do.  Snakemake's own loader (``yte``, PyYAML's
``FullLoader``) has the same YAML 1.1 rule; :func:`numbers_from_strings`
converts such strings of a config it loaded (a quoted ``"1e-3"`` too).
"""
from __future__ import annotations

import re

import yaml

from solver.errors import ParameterError

#: A number with an exponent, with or without a dot (YAML 1.2's float, which YAML 1.1 reads as a string).
EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class ConfigLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads ``1e-3``, ``5E4``, ``1.0e9`` as floats."""


ConfigLoader.add_implicit_resolver("tag:yaml.org,2002:float", EXPONENT_FLOAT, list("-+0123456789."))


def parse_value(text):
    """One YAML value (as ``--set key=value`` gives it), read by :class:`ConfigLoader`."""
    return yaml.load(text, Loader=ConfigLoader)


def load_yaml(path, allow_empty=False):
    """The content of the YAML file ``path``, read by :class:`ConfigLoader`.

    A syntax error raises :class:`ParameterError` naming the file, the line
    and the column; an empty (or comment-only) file is refused unless
    ``allow_empty`` (then ``{}``).  ``OSError`` passes through.
    """
    with open(path) as fh:
        text = fh.read()
    try:
        data = yaml.load(text, Loader=ConfigLoader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        lines = text.splitlines()
        line = lines[mark.line].strip() if mark is not None and mark.line < len(lines) else ""
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ParameterError(f"{path}{where}", line, f"not valid YAML ({err.problem or err.context})") from None
    except yaml.YAMLError as err:
        raise ParameterError(str(path), None, f"not valid YAML ({err})") from None
    if data is None:
        if allow_empty:
            return {}
        raise ParameterError(str(path), text.strip()[:80], "the file is empty or has only comments: "
                             "a config must be a mapping of settings")
    return data


def numbers_from_strings(data):
    """``data`` (mappings and lists, changed in place) with every string like ``1e-3`` made a float."""
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in list(items):
        if isinstance(value, str) and EXPONENT_FLOAT.match(value):
            data[key] = float(value.replace("_", ""))
        elif isinstance(value, (dict, list)):
            numbers_from_strings(value)
    return data

"""The config schema (``config/schema.yaml``): read once, and its per-key rules of a scenario applied to a value.

The schema owns the limits, enums and types of every scenario key.  The
config check (:mod:`solver.collapse.config`) validates whole configs
against it; :class:`~solver.collapse.scenario.Scenario` checks each of its
values against the same per-key rules with :func:`check_scenario_value`, so
an entry of a config and a scenario built in Python obey one set of rules.
This module sits apart from both because ``config`` imports ``scenario``.
"""
from __future__ import annotations

import functools
import os

from solver.errors import ParameterError
from solver.yamlfile import load_yaml

#: The JSON schema of a config (the Snakefile validates Snakemake's config against the same file).
SCHEMA_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                           "config", "schema.yaml")

#: A value whose repr is longer is shown by its type and length in a message (the rule is always kept).
SHORT_VALUE = 80

#: Keys that existed once, and what became of them (a config written for an older version is told, not just
#: refused): key -> what to write instead.
RETIRED_KEYS = {
    "tol": "split by meaning: residual_tol (stopping: residuals) and increment_tol (stopping: increments)",
    "warm_start": "removed: each step starts from the previous step's multipliers",
    "anderson_depth": "removed with accelerator: anderson (accelerator: none or nesterov)",
}


def retired_key_hint(key):
    """`` (key: what became of it)`` for a retired key, else ``""``."""
    return f" ({key}: {RETIRED_KEYS[key]})" if key in RETIRED_KEYS else ""


_LIMITS = (("exclusiveMinimum", ">"), ("minimum", ">="), ("exclusiveMaximum", "<"), ("maximum", "<="))
_NOUNS = {"number": ("a number", "numbers"), "integer": ("an integer", "integers"),
          "boolean": ("true or false", "booleans"), "string": ("a string", "strings"), "null": ("null", "null")}


@functools.lru_cache(maxsize=None)
def schema():
    """The config schema (``config/schema.yaml``), read once."""
    return load_yaml(SCHEMA_PATH)


def scenario_properties():
    """``{key: rule}`` of the schema's ``$defs/scenario``: the per-key rules of a scenario."""
    return schema()["$defs"]["scenario"]["properties"]


def check_scenario_value(key, value):
    """Raise :class:`ParameterError` naming ``key``, the value and the rule unless ``value`` obeys the
    schema's rule of scenario key ``key`` (a tuple is checked as the list a config would hold)."""
    if isinstance(value, tuple):
        value = list(value)
    if not _validator(key).is_valid(value):
        raise ParameterError(key, short(value), "must be " + rule_words(scenario_properties()[key]))


def rule_words(rule, plural=False):
    """A schema rule in words: ``{type: number, exclusiveMinimum: 0, maximum: 100}`` -> ``a number > 0 and <= 100``."""
    if "enum" in rule:
        return ("each " if plural else "") + f"one of {tuple(rule['enum'])}"
    kinds = rule.get("type", [])
    kinds = [kinds] if isinstance(kinds, str) else list(kinds)
    if kinds == ["array"]:
        most = f"at most {rule['maxItems']} " if "maxItems" in rule else ""
        return f"a list of {most}{rule_words(rule.get('items', {}), plural=True)}"
    limits = " and ".join(f"{sign} {rule[limit]:g}" for limit, sign in _LIMITS if limit in rule)
    words = [_NOUNS[kind][plural] + (f" {limits}" if limits and kind in ("number", "integer") else "")
             for kind in kinds]
    return " or ".join(words) or "any value"


def short(value):
    """``value``, or ``'<type> of <n> entries'`` when its repr is long (a message keeps its rule readable)."""
    if isinstance(value, str):
        return value if len(value) <= SHORT_VALUE else value[:SHORT_VALUE - 3] + "..."
    try:
        size = len(value)
    except TypeError:
        size = None
    if size is not None and size > SHORT_VALUE:     # not the repr of 100 000 entries, to shorten it after
        return f"{type(value).__name__} of {size} entries"
    text = repr(value)
    if len(text) <= SHORT_VALUE:
        return value
    return f"{type(value).__name__} of {size} entries" if size is not None else text[:SHORT_VALUE - 3] + "..."


@functools.lru_cache(maxsize=None)
def _validator(key):
    import jsonschema     # only when a scenario is checked: the Snakefile's imports stay light

    rule = scenario_properties()[key]
    # the same rule with "items" last: a validator stops at the first keyword broken, so a list over maxItems
    # is refused without validating each of its items first (0.8 s for 100 000 times otherwise)
    rule = {name: rule[name] for name in sorted(rule, key=lambda name: name == "items")}
    return jsonschema.validators.validator_for(schema())(rule)

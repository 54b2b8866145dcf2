"""Configs of named collapse scenarios over shared defaults, and the command-line options that name one.

A config (a YAML file or Snakemake's ``config``) has the form::

    defaults:            # optional: overrides of the paper's values for every scenario
      dt: 1.0e-3
    scenarios:
      mu_i_theta0: {law: mu_i}
      eta1_theta16: {theta: 16, bed_length: 2.0}

Each scenario sets only what differs from the defaults, which themselves
override the documented values of :class:`solver.collapse.scenario.Scenario`.  A
file may also be one flat scenario mapping.  Errors name the source, the
scenario, the key and the rule.

Every entry point checks a config the same way, with :func:`check_config`
(the command line and the scripts through :func:`load_config`, the
Snakefile on Snakemake's ``config``; one scenario, as a rule hands it to
its script with ``--scenario-json``, by its per-scenario part
:func:`check_scenario`): numbers written ``1e-3`` read as
numbers (:mod:`solver.yamlfile`), NaN and infinity refused for every
numeric key, the JSON schema ``config/schema.yaml`` (limits, enums, the
scenario-name pattern matched against the whole name), then the rules
between keys of :class:`Scenario`.  A file's bytes, duplicate keys and
aliases are checked as it is read (:mod:`solver.yamlfile`; JSON by
:func:`json_value`).  A long value is shortened in a message, never the
rule it breaks.
Scenarios identical but for their names are reported by name with a
warning on stderr (not an error: each stays a valid run, but it is
probably a mistake; the pipeline would simulate both).
"""
from __future__ import annotations

import difflib
import functools
import json
import math
import sys

import yaml

from solver.errors import ParameterError
from solver.collapse.scenario import Scenario
# the schema's path and reader live in solver.collapse.schema, which Scenario also reads for its per-key rules
from solver.collapse.schema import SCHEMA_PATH, retired_key_hint, schema  # noqa: F401  (SCHEMA_PATH, schema: public here, common.smk)
from solver.collapse.schema import short
from solver.yamlfile import ConfigLoader, RefusedYAML, load_yaml, numbers_from_strings, read_text


def check_config(data, source="config", study=False):
    """``{name: Scenario}`` of a config mapping, checked as every entry point checks it.

    ``data`` is a config (``scenarios`` and optional ``defaults``, or one
    flat scenario mapping with an optional ``name``, checked by
    :func:`check_scenario`); exponent-form strings in it are made numbers in
    place.  ``study``: the pipeline's config, which must have ``scenarios``
    (its other sections are optional: their defaults are in the schema,
    filled in by workflow/rules/common.smk).  Raises
    :class:`ParameterError` naming ``source``, the key, the value and the
    rule broken (one or two lines).
    """
    if not isinstance(data, dict):
        raise ParameterError(source, short(data), "a config must be a mapping of settings")
    if not (study or "scenarios" in data):
        scenario = check_scenario(data, source)
        return {scenario.name: scenario}
    numbers_from_strings(data)
    require_finite(data, source)
    full = schema()
    _validate(data, full, source)
    scenarios = scenarios_from_config(data, source)
    warn_identical(scenarios, source)
    return scenarios


def check_scenario(entries, source, name_rule="scenario_name"):
    """The :class:`Scenario` of one flat mapping of scenario keys, checked as an entry of a config is.

    The same steps as :func:`check_config` (exponent strings made numbers,
    NaN and infinity refused, the schema's ``$defs/scenario``, the rules
    between keys); an optional ``name`` must match the schema's
    ``$defs/<name_rule>``: ``scenario_name`` for a config file,
    ``run_name`` for what the pipeline hands to a script (its derived run
    names also hold ``-``).
    """
    if not isinstance(entries, dict):
        raise ParameterError(source, short(entries), "must be a mapping of scenario keys")
    numbers_from_strings(entries)
    require_finite(entries, source)
    full = schema()
    _validate({k: v for k, v in entries.items() if k != "name"},
              {"$schema": full["$schema"], "$defs": full["$defs"], "$ref": "#/$defs/scenario"}, source)
    if "name" in entries:
        _validate(entries["name"], {"$schema": full["$schema"], "$defs": full["$defs"],
                                    "$ref": f"#/$defs/{name_rule}"}, f"{source}: name")
    return scenario_from_entries(source, entries.get("name", "collapse"), entries)


def scenario_from_json(text, source="--scenario-json"):
    """The :class:`Scenario` of the JSON mapping ``text`` (what the pipeline's rules pass), by :func:`check_scenario`.

    A hand-edited or hand-written JSON is refused exactly as the same
    entry in a YAML config would be (schema, finite numbers, rules between
    keys); a pipeline run's name may also hold ``-`` (``run_name``).  A key
    given twice is refused (:func:`json_value`).
    """
    entries = json_value(text, source)
    if not isinstance(entries, dict):
        raise ParameterError(source, short(entries), "must be a JSON mapping of scenario keys")
    return check_scenario(entries, source, name_rule="run_name")


class _DuplicateKey(Exception):
    pass


def _no_duplicates(pairs):
    keys = [key for key, _ in pairs]
    if len(set(keys)) < len(keys):
        raise _DuplicateKey(next(key for i, key in enumerate(keys) if key in keys[:i]))
    return dict(pairs)


def json_value(text, source):
    """The value of the JSON ``text``; invalid JSON and a key given twice in one object are refused.

    The standard library keeps the last of two equal keys silently; the
    hook that sees them knows no positions, so on that (rare) path the text
    is scanned again by :func:`_duplicate_positions` for both lines.
    """
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates)
    except json.JSONDecodeError as err:
        raise ParameterError(source, short(text), f"not valid JSON ({err})") from None
    except RecursionError:
        raise ParameterError(source, short(text), "nested too deeply: scenario settings are one mapping"
                             ) from None
    except _DuplicateKey as err:
        first, second = _duplicate_positions(text)
        raise ParameterError(f"{source}, line {second[0]}, column {second[1]}", err.args[0],
                             f"key given twice in one object (first on line {first[0]}, column {first[1]}): "
                             "each key is given once (JSON would keep the last one silently)") from None


def _duplicate_positions(text):
    """``((line, column), (line, column))`` of the first key given twice in one object of the valid JSON ``text``:
    JSON text is YAML, whose loader (:class:`solver.yamlfile.ConfigLoader`) knows where each key is."""
    try:
        yaml.load(text, Loader=ConfigLoader)
    except RefusedYAML as err:
        if err.first is not None:
            return err.first, (err.line, err.column)
    except yaml.YAMLError:          # JSON that YAML 1.1 reads otherwise (a tab, an escape): no positions
        pass
    return ("?", "?"), ("?", "?")


def read_config_file(path):
    """The content of the config file ``path`` as Snakemake reads it (JSON if it is JSON, else YAML), by these readers.

    Snakemake's loader (``json``, then ``yte``/PyYAML) keeps the last of two
    equal keys silently, reads any bytes Python can decode, and leaves
    aliases unbounded for the check to walk; the Snakefile reads each
    config file again with this to refuse them as the command line does.
    """
    text = read_text(path)
    try:
        json.loads(text)
    except (ValueError, RecursionError):
        return load_yaml(path)
    return json_value(text, str(path))


def load_config(path, name=None, overrides=None):
    """``{name: Scenario}`` of the YAML config file ``path``, checked by :func:`check_config`.

    ``overrides`` (scenario keys) replace those of scenario ``name`` (or of
    the file's only scenario) before the check, so they obey the same rules.
    """
    data = load_yaml(path)
    source = str(path)
    if overrides and isinstance(data, dict):
        source = f"{path} with --set"
        entries = data.get("scenarios")
        if isinstance(entries, dict):
            chosen = name if name is not None else (next(iter(entries)) if len(entries) == 1 else None)
            if chosen in entries and isinstance(entries[chosen] or {}, dict):
                entries[chosen] = {**(entries[chosen] or {}), **overrides}
        else:
            data.update(overrides)
    return check_config(data, source)


def require_finite(data, source, path=""):
    """Refuse NaN and infinity anywhere in ``data`` (whether the chosen law uses the key or not)."""
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        where = f"{path}[{key!r}]"
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"{source}: {where}", value, "must be a finite number (NaN and infinity are refused)")
        require_finite(value, source, where)


def warn_identical(scenarios, source, stream=None):
    """A warning line on stderr for each group of scenarios whose settings are the same; returns the groups."""
    groups = {}
    for name, scenario in scenarios.items():
        settings = {k: v for k, v in scenario.as_dict().items() if k != "name"}
        groups.setdefault(json.dumps(settings, sort_keys=True, default=str), []).append(name)
    same = [names for names in groups.values() if len(names) > 1]
    for names in same:
        print(f"warning: {source}: scenarios {', '.join(repr(n) for n in names)} are identical but for "
              "their names (each would be simulated)", file=stream or sys.stderr)
    return same


def _validate(instance, schema_, source):
    """The first error of ``instance`` against the JSON schema, as a :class:`ParameterError` of a line or two."""
    import jsonschema

    validator = _full_match_validator(jsonschema.validators.validator_for(schema_))(schema_)
    error = jsonschema.exceptions.best_match(validator.iter_errors(instance))
    if error is None:
        return
    where = "".join(f"[{p!r}]" for p in error.absolute_path)
    if error.validator == "additionalProperties" and isinstance(error.instance, dict):
        known = error.schema.get("properties", {})
        extra = next(k for k in error.instance if k not in known)
        close = difflib.get_close_matches(str(extra), list(known), n=1)
        hint = retired_key_hint(str(extra)) or (f" (did you mean {close[0]!r}?)" if close else "")
        raise ParameterError(f"{source}: {where}[{extra!r}]", short(error.instance[extra]),
                             f"unknown key{hint}; the keys and their limits are in config/schema.yaml")
    value = short(error.instance)
    # jsonschema's message starts with the value's repr: a long one is shortened there too, never the rule
    rule = error.message if value is error.instance else error.message.replace(repr(error.instance), "the value")
    if error.validator in _COUNTS:
        bound, unit = _COUNTS[error.validator]
        rule += f" ({bound} {error.validator_value} {unit})"
    raise ParameterError(f"{source}: {where}" if where else source, value, rule)


#: The limit a count rule's message leaves out (jsonschema says "is too long", not how long it may be).
_COUNTS = {"maxItems": ("at most", "items"), "minItems": ("at least", "items"), "maxProperties": ("at most", "entries"),
           "minProperties": ("at least", "entries"), "maxLength": ("at most", "characters"),
           "minLength": ("at least", "characters")}


@functools.lru_cache(maxsize=None)
def _full_match_validator(base):
    """``base`` (a jsonschema validator class) whose ``pattern`` must match the whole string.

    Python's ``re.search`` (jsonschema's) lets ``$`` match before a trailing
    newline, so ``"abc\\n"`` matched ``^[A-Za-z]...$``; ECMA-262's ``$``
    (the schema's dialect) does not.  Every pattern of config/schema.yaml is
    anchored ``^...$``, so a full match is what it means.
    """
    import re

    import jsonschema

    def pattern(validator, regex, instance, _schema):
        if validator.is_type(instance, "string") and not re.fullmatch(regex, instance):
            yield jsonschema.ValidationError(f"{instance!r} does not match {regex!r} (the whole string)")

    return jsonschema.validators.extend(base, {"pattern": pattern})


def scenarios_from_config(config, source="config"):
    """``{name: Scenario}`` of a config mapping with ``scenarios`` (and optional ``defaults``)."""
    if not isinstance(config, dict):
        raise ParameterError(source, type(config).__name__, "a config must be a mapping")
    if "scenarios" not in config:
        name = config.get("name", "collapse")
        return {name: scenario_from_entries(source, name, config)}
    defaults = config.get("defaults") or {}
    scenarios = config["scenarios"] or {}
    if not isinstance(defaults, dict):
        raise ParameterError(f"{source}: defaults", short(defaults), "must be a mapping of scenario keys")
    if not isinstance(scenarios, dict) or not scenarios:
        raise ParameterError(f"{source}: scenarios", short(scenarios), "must be a non-empty mapping name -> settings")
    out = {}
    for name, entries in scenarios.items():
        if entries is not None and not isinstance(entries, dict):
            raise ParameterError(f"{source}: scenario '{name}'", short(entries), "must be a mapping of scenario keys")
        out[str(name)] = scenario_from_entries(source, str(name), {**defaults, **(entries or {})})
    return out


def scenario_from_entries(source, name, entries):
    """The :class:`Scenario` ``name`` of ``entries`` (a mapping of scenario keys); errors name ``source`` and ``name``."""
    try:
        return Scenario.from_dict({k: v for k, v in entries.items() if k != "name"}, name=name)
    except ParameterError as err:
        raise ParameterError(f"{source}: scenario '{name}': {err.key}", err.value, err.rule) from None
    except TypeError as err:
        raise ParameterError(f"{source}: scenario '{name}'", short(entries), f"wrong type of a value ({err})") from None


def add_scenario_arguments(parser):
    """The two ways a script is told its scenario: a config file and a name, or the settings as JSON."""
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--config", help="YAML config file with 'scenarios' (use with --scenario)")
    group.add_argument("--scenario-json", help="the scenario's settings as a JSON mapping (as Snakemake passes them)")
    parser.add_argument("--scenario", help="name of the scenario in --config")


def add_checkpoint_arguments(parser):
    """``--checkpoint FILE`` and ``--checkpoint-every SECONDS`` (see :func:`solver.collapse.simulation.resumable_simulation`)."""
    parser.add_argument("--checkpoint", help="checkpoint file: written during the run, resumed from if present, "
                                             "removed at the end")
    parser.add_argument("--checkpoint-every", type=float, default=300.0,
                        help="seconds of wall time between checkpoints (default 300)")


def check_checkpoint_arguments(args):
    """Reject a negative ``--checkpoint-every`` (:class:`ParameterError`)."""
    if not args.checkpoint_every >= 0:
        raise ParameterError("--checkpoint-every", args.checkpoint_every, "must be a number of seconds >= 0")


def scenario_from_arguments(args):
    """The :class:`Scenario` named by :func:`add_scenario_arguments`' options."""
    if args.scenario_json is not None:
        return scenario_from_json(args.scenario_json)
    return select_scenario(load_config(args.config), args.scenario, args.config)


def select_scenario(scenarios, name, source):
    """``scenarios[name]``; ``name`` may be None when there is only one."""
    if name is None:
        if len(scenarios) != 1:
            raise ParameterError("--scenario", None, f"{source} has several scenarios: " + ", ".join(scenarios))
        return next(iter(scenarios.values()))
    if name not in scenarios:
        raise ParameterError("--scenario", name, f"not in {source}; known: " + ", ".join(scenarios))
    return scenarios[name]

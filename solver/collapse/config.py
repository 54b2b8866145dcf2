"""Configs of named collapse scenarios over shared defaults, and the command-line options that name one.

A config (a YAML file or Snakemake's ``config``) has the form::

    defaults:            # optional: overrides of the paper's values for every scenario
      dt: 1.0e-3
    scenarios:
      mu_i_theta0: {law: mu_i}
      eta1_theta16: {theta: 16, bed_length: 2.0}

Each scenario sets only what differs from the defaults, which themselves
override the documented values of :class:`solver.scenario.Scenario`.  A
file may also be one flat scenario mapping.  Errors name the source, the
scenario, the key and the rule.
"""
from __future__ import annotations

import yaml

from solver.errors import ParameterError
from solver.collapse.scenario import Scenario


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
        raise ParameterError(f"{source}: defaults", defaults, "must be a mapping of scenario keys")
    if not isinstance(scenarios, dict) or not scenarios:
        raise ParameterError(f"{source}: scenarios", scenarios, "must be a non-empty mapping name -> settings")
    out = {}
    for name, entries in scenarios.items():
        if entries is not None and not isinstance(entries, dict):
            raise ParameterError(f"{source}: scenario '{name}'", entries, "must be a mapping of scenario keys")
        out[str(name)] = scenario_from_entries(source, str(name), {**defaults, **(entries or {})})
    return out


def load_scenarios(path):
    """``{name: Scenario}`` from a YAML config file."""
    with open(path) as fh:
        data = yaml.safe_load(fh) or {}
    return scenarios_from_config(data, source=str(path))


def scenario_from_entries(source, name, entries):
    """The :class:`Scenario` ``name`` of ``entries`` (a mapping of scenario keys); errors name ``source`` and ``name``."""
    try:
        return Scenario.from_dict({k: v for k, v in entries.items() if k != "name"}, name=name)
    except ParameterError as err:
        raise ParameterError(f"{source}: scenario '{name}': {err.key}", err.value, err.rule) from None
    except TypeError as err:
        raise ParameterError(f"{source}: scenario '{name}'", entries, f"wrong type of a value ({err})") from None


def add_scenario_arguments(parser):
    """The two ways a script is told its scenario: a config file and a name, or the settings as JSON."""
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--config", help="YAML config file with 'scenarios' (use with --scenario)")
    group.add_argument("--scenario-json", help="the scenario's settings as a JSON mapping (as Snakemake passes them)")
    parser.add_argument("--scenario", help="name of the scenario in --config")


def add_checkpoint_arguments(parser):
    """``--checkpoint FILE`` and ``--checkpoint-every SECONDS`` (see :func:`solver.collapse.resumable_simulation`)."""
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
    import json

    if args.scenario_json is not None:
        try:
            entries = json.loads(args.scenario_json)
        except json.JSONDecodeError as err:
            raise ParameterError("--scenario-json", args.scenario_json[:80], f"not valid JSON ({err})") from None
        if not isinstance(entries, dict):
            raise ParameterError("--scenario-json", entries, "must be a JSON mapping of scenario keys")
        return scenario_from_entries("--scenario-json", entries.get("name", "collapse"), entries)
    return select_scenario(load_scenarios(args.config), args.scenario, args.config)


def select_scenario(scenarios, name, source):
    """``scenarios[name]``; ``name`` may be None when there is only one."""
    if name is None:
        if len(scenarios) != 1:
            raise ParameterError("--scenario", None, f"{source} has several scenarios: " + ", ".join(scenarios))
        return next(iter(scenarios.values()))
    if name not in scenarios:
        raise ParameterError("--scenario", name, f"not in {source}; known: " + ", ".join(scenarios))
    return scenarios[name]

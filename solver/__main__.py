"""Command line: run one collapse scenario from a config file.

    python -m solver run CONFIG.yaml [--scenario NAME] [--set key=value ...] [--out DIR]
    python -m solver list CONFIG.yaml

A config file is either one flat scenario mapping, or
``{defaults: {...}, scenarios: {name: {...}, ...}}`` where each scenario sets
only what differs from the defaults (which themselves override the paper's
values of :class:`solver.scenario.Scenario`).  Progress (time, front,
iterations, ETA) is printed while the run goes; ``--out`` writes the time
series (CSV) and the metrics (JSON) atomically.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import yaml

from .errors import ParameterError
from .scenario import Scenario


def load_scenarios(path):
    """``{name: Scenario}`` from a config file; errors name the file, the scenario and the key."""
    with open(path) as fh:
        data = yaml.safe_load(fh) or {}
    if not isinstance(data, dict):
        raise ParameterError(path, type(data).__name__, "a config file must be a mapping")
    if "scenarios" not in data:
        return {data.get("name", "collapse"): _scenario(path, data.get("name", "collapse"), data)}
    defaults = data.get("defaults") or {}
    out = {}
    for name, entries in (data["scenarios"] or {}).items():
        out[name] = _scenario(path, name, {**defaults, **(entries or {})})
    return out


def _scenario(path, name, entries):
    try:
        return Scenario.from_dict({k: v for k, v in entries.items() if k != "name"}, name=name)
    except ParameterError as err:
        raise ParameterError(f"{path}: scenario '{name}': {err.key}", err.value, err.rule) from None


def parse_assignment(text):
    key, sep, value = text.partition("=")
    if not sep:
        raise ParameterError("--set", text, "must be key=value")
    return key, yaml.safe_load(value)


class Progress:
    """Prints one line per ``every`` seconds of wall time: time, front, iterations, mass drift, ETA."""

    def __init__(self, scenario, every=2.0, stream=sys.stderr):
        self.scenario, self.every, self.stream = scenario, every, stream
        self.t0 = time.perf_counter()
        self.last = -1e9
        self.area0 = None

    def __call__(self, v):
        self.area0 = self.area0 or v["area"]
        now = time.perf_counter()
        if now - self.last < self.every:
            return
        self.last = now
        elapsed = now - self.t0
        eta = elapsed * (self.scenario.t_max - v["time"]) / max(v["time"], 1e-12)
        print(f"[{self.scenario.name}] t = {v['time']:.3f} s  x_f = {v['front_position']:.4f} m  "
              f"it = {v['iterations']:d}  max|u| = {v['max_speed']:.3f} m/s  "
              f"mass drift = {100 * (v['area'] / self.area0 - 1):+.3f} %  "
              f"elapsed {elapsed:.0f} s, ETA <= {eta:.0f} s (stops earlier at rest)",
              file=self.stream, flush=True)


def write_outputs(result, out):
    import pandas as pd
    os.makedirs(out, exist_ok=True)
    series = pd.DataFrame(result.time_series)
    for name, write in (("timeseries.csv", lambda p: series.to_csv(p, index=False)),
                        ("metrics.json", lambda p: open(p, "w").write(json.dumps(
                            {"scenario": result.scenario.as_dict(), "stop_reason": result.stop_reason,
                             **result.metrics}, indent=2)))):
        path = os.path.join(out, name)
        write(path + ".part")
        os.replace(path + ".part", path)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m solver", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one scenario")
    run.add_argument("config")
    run.add_argument("--scenario", help="name of the scenario (needed if the file has several)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario key, e.g. --set dt=5e-4")
    run.add_argument("--out", help="folder for timeseries.csv and metrics.json")
    run.add_argument("--progress-every", type=float, default=2.0, help="seconds between progress lines")
    listing = sub.add_parser("list", help="list the scenarios of a config file")
    listing.add_argument("config")
    args = parser.parse_args(argv)
    try:
        scenarios = load_scenarios(args.config)
        if args.command == "list":
            for name in scenarios:
                print(name)
            return 0
        if args.scenario is None and len(scenarios) != 1:
            raise ParameterError("--scenario", None, "the file has several scenarios: "
                                 + ", ".join(scenarios))
        name = args.scenario or next(iter(scenarios))
        if name not in scenarios:
            raise ParameterError("--scenario", name, "not in the file; known: " + ", ".join(scenarios))
        scenario = scenarios[name]
        overrides = dict(parse_assignment(a) for a in args.set)
        if overrides:
            scenario = Scenario.from_dict({**scenario.as_dict(), **overrides})
    except (ParameterError, OSError, yaml.YAMLError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    from .collapse import SimulationError, run_collapse
    try:
        result = run_collapse(scenario, progress=Progress(scenario, args.progress_every))
    except SimulationError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    m = result.metrics
    print(f"[{scenario.name}] {result.stop_reason}: r_f = {m['runout']:.4f} m, h_f = {m['final_height']:.4f} m, "
          f"t_f = {m['front_stop_time']:.3f} s, mass drift = {100 * m['mass_drift']:+.3f} %, "
          f"{m['steps']} steps, {m['total_iterations']} ALG iterations, {m['wall_time']:.1f} s")
    if args.out:
        write_outputs(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Command line (``python -m solver``): run one collapse scenario from a config file, and read an archive's
energy budget.

    python -m solver run CONFIG.yaml [--scenario NAME] [--set key=value ...] [--out DIR] [--checkpoint FILE]
    python -m solver list CONFIG.yaml
    python -m solver budget ARCHIVE.nc

A config file is either one flat scenario mapping, or
``{defaults: {...}, scenarios: {name: {...}, ...}}`` where each scenario sets
only what differs from the defaults (which themselves override the paper's
values of :class:`solver.collapse.scenario.Scenario`).  The file and the ``--set``
values are checked as the pipeline checks its config
(:func:`solver.collapse.config.check_config`: schema, finite numbers, rules
between keys; ``5e-4`` is a number) before anything runs, and so are the output
paths (``--out``, ``--checkpoint``: writable, with room for the files).  Progress
(time, front, iterations, ETA) is printed while the run goes; ``--out`` writes the
time series (CSV), the metrics (JSON) and the archive (NetCDF), all three or none;
without ``--out`` the run writes nothing but its summary line.  If the outputs
cannot be written at the end, the checkpoint stays, so a rerun resumes from it.

``budget`` prints where gravity's work went in an archived run (:mod:`solver.collapse.energy`): at each
stored state's time and at the end, the work, E_k, each dissipated energy, the kinetic energy the mesh's
moves and remeshes changed and the unbalanced forces' work (J/m), and the area that holds half and 90 %
of the internal dissipation rate (:func:`~solver.collapse.energy.dissipation_area`).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

from solver.errors import ParameterError
from solver.collapse.config import add_checkpoint_arguments, check_checkpoint_arguments, load_config, select_scenario
from solver.collapse.outputs import check_run_outputs
from solver.yamlfile import parse_value


def parse_assignment(text):
    """``key=value`` of ``--set`` as ``(key, value)``, the value read as YAML (``5e-4`` a number)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ParameterError("--set", text, "must be key=value")
    try:
        return key.strip(), parse_value(value)
    except Exception as err:    # a yaml.YAMLError
        raise ParameterError(f"--set {key}", value, f"not a valid YAML value ({err})") from None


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


#: The files ``run --out DIR`` writes.
OUTPUT_FILES = ("timeseries.csv", "metrics.json", "collapse.nc")


def write_outputs(result, out):
    """timeseries.csv, metrics.json and the archive collapse.nc in ``out``: all three or none (each is written
    under a temporary name, and the three are renamed only once all are complete)."""
    import contextlib

    import pandas as pd

    from solver.io.archive import write_result
    from solver.atomic import atomic_output
    with contextlib.ExitStack() as stack:
        csv, metrics, archive = (stack.enter_context(atomic_output(os.path.join(out, name))) for name in OUTPUT_FILES)
        pd.DataFrame(result.time_series).to_csv(csv, index=False)
        with open(metrics, "w") as fh:
            fh.write(json.dumps(standard_json({"scenario": result.scenario.as_dict(),
                                               "stop_reason": result.stop_reason, **result.metrics}),
                                indent=2, allow_nan=False))
        write_result(result, archive)


def standard_json(value):
    """``value`` with every NaN or infinite float made None (``null``: JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: standard_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [standard_json(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def print_budget(path, stream=sys.stdout):
    """``python -m solver budget``: the energy budget of the archive at ``path`` (see the module docstring);
    returns the exit status (2, with one line naming the file, for an archive that cannot be read or was
    written without the budget)."""
    from solver.collapse import energy
    from solver.io.archive import ArchiveError, open_result, snapshot_meshes
    try:
        ds = open_result(path)
        if not energy.has_budget(ds):
            raise ArchiveError(path, "gravity_power", "the run was archived without the energy budget (by a "
                                                       "version of before 2026-12-21): run it again")
    except ArchiveError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    b, t = energy.budget(ds), ds["time"].values
    snapshots = {round(float(m["time"]), 9): m for m in snapshot_meshes(ds)}
    columns = ("gravity_work", *energy.SHARES)
    print(f"{ds.attrs['scenario_name']}: {path}, energies in J/m; A50 / A90 the areas (cm^2) holding half / "
          "90 % of the internal dissipation rate P_int (W/m)", file=stream)
    print("t (s)  " + "  ".join(f"{energy.SHARE_LABELS[name]:>17s}" for name in columns)
          + "        P_int    A50    A90", file=stream)
    for time_ in sorted(set(snapshots) | {round(float(t[-1]), 9)}):
        i = min(int(np.searchsorted(t, time_ - 1e-9)), len(t) - 1)
        line = f"{t[i]:6.3f} " + "  ".join(f"{b[name][i]:17.5f}" for name in columns)
        if time_ in snapshots:
            (a50, rate), (a90, _) = (energy.dissipation_area(snapshots[time_], f) for f in (0.5, 0.9))
            line += f"  {rate:11.3f} {a50 * 1e4:6.1f} {a90 * 1e4:6.1f}"
        print(line, file=stream)
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m solver", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one scenario")
    run.add_argument("config")
    run.add_argument("--scenario", help="name of the scenario (needed if the file has several)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario key, e.g. --set dt=5e-4")
    run.add_argument("--out", help="folder for timeseries.csv, metrics.json and collapse.nc (NetCDF)")
    run.add_argument("--progress-every", type=float, default=2.0, help="seconds between progress lines")
    add_checkpoint_arguments(run)
    listing = sub.add_parser("list", help="list the scenarios of a config file")
    listing.add_argument("config")
    budget = sub.add_parser("budget", help="print the energy budget of an archived run (collapse.nc)")
    budget.add_argument("archive")
    args = parser.parse_args(argv)
    if args.command == "budget":
        return print_budget(args.archive)
    try:
        overrides = dict(parse_assignment(a) for a in getattr(args, "set", []))
        scenarios = load_config(args.config, getattr(args, "scenario", None), overrides)
        if args.command == "list":
            for name in scenarios:
                print(name)
            return 0
        scenario = select_scenario(scenarios, args.scenario, args.config)
        check_checkpoint_arguments(args)
        check_run_outputs(scenario, folder=args.out, checkpoint=args.checkpoint)
    except (ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    from solver.collapse.simulation import SimulationError, remove_checkpoint, resumable_simulation
    simulation = resumable_simulation(scenario, args.checkpoint, args.checkpoint_every,
                                      Progress(scenario, args.progress_every),
                                      log=lambda message: print(message, file=sys.stderr))
    try:
        result = simulation.run()
    except SimulationError as err:
        print(f"error: {err}", file=sys.stderr)
        remove_checkpoint(args.checkpoint)
        return 1
    m = result.metrics
    print(f"[{scenario.name}] {result.stop_reason}: r_f = {m['runout']:.4f} m, h_f = {m['final_height']:.4f} m, "
          f"t_f = {m['front_stop_time']:.3f} s, mass drift = {100 * m['mass_drift']:+.3f} %, "
          f"{m['steps']} steps, {m['total_iterations']} {scenario.step_solver} iterations, "
          f"{m['factorisations']} factorisations, {m['back_substitutions']} back-substitutions, {m['wall_time']:.1f} s")
    if args.out:
        try:
            write_outputs(result, args.out)
        except (OSError, RuntimeError) as err:   # netCDF4 reports a full disk as RuntimeError("NetCDF: HDF error")
            kept = f"; the checkpoint {args.checkpoint} is kept" if args.checkpoint else ""
            print(f"error: {args.out}: the outputs could not be written ({type(err).__name__}: {err}){kept}",
                  file=sys.stderr)
            return 1
    remove_checkpoint(args.checkpoint)
    return 0


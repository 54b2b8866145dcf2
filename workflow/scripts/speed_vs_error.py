"""The speed-against-error table, figure and report section from the sweep's runs (rule speed_vs_error).

    python workflow/scripts/speed_vs_error.py --config config/config.yaml --csv results/speed_vs_error/table.csv \
        --nc results/speed_vs_error/table.nc --figure paper_figures/speed_vs_error.png \
        --section results/speed_vs_error/section.md results/speed_vs_error/*/collapse.nc

The sweep (cases, base settings, levels) is read from the config's
``speed_vs_error`` section (solver/speed.py); every run of it must be given.
"""
import argparse
import json
import os
import sys

import yaml

import solver  # noqa: F401  (netCDF4 before dolfinx)
from solver import speed
from solver.archive import ArchiveError, open_results, write_atomic
from solver.errors import ParameterError


def table_dataset(rows):
    import numpy as np
    import xarray as xr

    index = np.arange(len(rows))
    data = {}
    for key in rows[0]:
        values = [row[key] for row in rows]
        if isinstance(values[0], str):
            values = np.array(values, dtype=object)
        elif isinstance(values[0], (bool, np.bool_)):
            values = np.array(values, dtype=np.int8)
        attrs = {}
        for column, long_name, units in speed.ERRORS.values():
            if key == column:
                attrs = dict(long_name=long_name, units=units)
        data[key] = xr.DataArray(np.asarray(values), dims="row", attrs=attrs)
    return xr.Dataset(data, coords=dict(row=index), attrs=dict(
        Conventions="CF-1.11", title="Speed against error of the collapse solver (solver/speed.py)"))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+")
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--config", help="YAML config with a speed_vs_error section")
    group.add_argument("--section-json", help="the speed_vs_error section as JSON (as Snakemake passes it)")
    parser.add_argument("--csv", required=True)
    parser.add_argument("--nc", required=True)
    parser.add_argument("--figure", required=True)
    parser.add_argument("--section", required=True)
    parser.add_argument("--dpi", type=int, default=150)
    args = parser.parse_args(argv)
    try:
        if args.config:
            with open(args.config) as fh:
                section, source = (yaml.safe_load(fh) or {}).get("speed_vs_error"), f"{args.config}: speed_vs_error"
        else:
            section, source = json.loads(args.section_json), "--section-json"
        runs, membership = speed.sweep_runs(section, source=source)
        datasets = open_results(args.results)
        missing = sorted(set(runs) - set(datasets))
        if missing:
            raise ParameterError("results", missing, "every run of the sweep must be given")
    except (ArchiveError, ParameterError, OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    datasets = {name: datasets[name] for name in runs}
    rows = speed.speed_table(datasets, section, membership)
    estimates = speed.reference_estimates(datasets, section, membership)
    import pandas as pd

    frame = pd.DataFrame(rows)
    os.makedirs(os.path.dirname(os.path.abspath(args.csv)), exist_ok=True)
    frame.to_csv(args.csv + ".part", index=False)
    os.replace(args.csv + ".part", args.csv)
    write_atomic(table_dataset(rows), args.nc)
    speed.figure(rows, estimates, args.figure, args.dpi)
    figure_link = os.path.relpath(os.path.abspath(args.figure), os.path.abspath("paper_figures"))
    text = speed.report_section(rows, estimates, figure_link)
    with open(args.section + ".part", "w") as fh:
        fh.write(text)
    os.replace(args.section + ".part", args.section)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

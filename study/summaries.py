"""What the summary scripts of a config section share (speed against error, hard cases).

Each reads the section (from a config file or as JSON from Snakemake), the
archived runs it names, and writes a table (CSV and NetCDF), a figure and a
Markdown section of the reproduction report, each atomically.
"""
from __future__ import annotations

import json
import os

import yaml

from solver.io.archive import open_results, rows_dataset, write_atomic
from solver.atomic import atomic_output, write_text
from solver.errors import ParameterError


def add_summary_arguments(parser, section):
    """The result files, the config section (``--config`` or ``--section-json``) and the four outputs."""
    parser.add_argument("results", nargs="+", help="collapse.nc files of every run of the section")
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--config", help=f"YAML config with a {section} section")
    group.add_argument("--section-json", help=f"the {section} section as JSON (as Snakemake passes it)")
    parser.add_argument("--csv", required=True)
    parser.add_argument("--nc", required=True)
    parser.add_argument("--figure", required=True)
    parser.add_argument("--section", required=True)
    parser.add_argument("--dpi", type=int, default=150)


def summary_inputs(args, section_name, reader):
    """``(section, grouping, datasets)``: the section, the second value of ``reader(section)`` and
    ``{run: dataset}`` in the section's order; raises ``ParameterError`` or ``ArchiveError``."""
    if args.config:
        try:
            with open(args.config) as fh:
                section = (yaml.safe_load(fh) or {}).get(section_name)
        except yaml.YAMLError as err:
            raise ParameterError(args.config, None, f"not valid YAML ({err})") from None
        source = f"{args.config}: {section_name}"
    else:
        try:
            section = json.loads(args.section_json)
        except json.JSONDecodeError as err:
            raise ParameterError("--section-json", args.section_json[:80], f"not valid JSON ({err})") from None
        source = "--section-json"
    runs, grouping = reader(section, source=source)
    datasets = open_results(args.results)
    missing = sorted(set(runs) - set(datasets))
    if missing:
        raise ParameterError("results", missing, f"every run of {section_name} must be given")
    return section, grouping, {name: datasets[name] for name in runs}


def write_summary(args, rows, title, text, column_attrs=None):
    """The table as CSV and NetCDF, and the report section ``text``."""
    import pandas as pd

    with atomic_output(args.csv) as partial:
        pd.DataFrame(rows).to_csv(partial, index=False)
    write_atomic(rows_dataset(rows, title, column_attrs), args.nc)
    write_text(args.section, text)


def figure_link(args):
    """Path of the figure relative to ``paper_figures/``, where the report is."""
    return os.path.relpath(os.path.abspath(args.figure), os.path.abspath("paper_figures"))


def summary_main(argv, description, section_name, reader, summarise):
    """The whole summary script: arguments, inputs, then ``summarise(args, section, grouping, datasets)``,
    which draws the figure and returns ``(rows, report text, table title, column attributes)``.
    Bad input exits with status 2 and a message, before anything is written."""
    import argparse
    import sys

    from solver.io.archive import ArchiveError

    parser = argparse.ArgumentParser(description=description)
    add_summary_arguments(parser, section_name)
    args = parser.parse_args(argv)
    try:
        section, grouping, datasets = summary_inputs(args, section_name, reader)
    except (ArchiveError, ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    rows, text, title, column_attrs = summarise(args, section, grouping, datasets)
    write_summary(args, rows, title, text, column_attrs)
    print(text)
    return 0

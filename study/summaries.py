"""What the summary scripts share: tables written as CSV and NetCDF; the sections of the config (speed against
error, hard cases); the metrics table of every scenario.

A section's script reads the section (from a config file or as JSON from
Snakemake), the archived runs it names, and writes a table (CSV and
NetCDF), a figure and a Markdown section of the reproduction report, each
atomically.
"""
from __future__ import annotations

import json
import os

from solver.atomic import atomic_output, write_text
from solver.errors import ParameterError
from solver.fields import METRICS
from solver.yamlfile import load_yaml
from solver.io.archive import metrics_dataset, metrics_row, open_results, rows_dataset, write_atomic
from study.outputs import CSV_BYTES, FIGURE_BYTES, NETCDF_TABLE_BYTES, REPORT_BYTES, check_outputs


def write_table(rows, csv, nc, dataset, float_format=None):
    """``rows`` (a list of dicts) as CSV at ``csv`` and ``dataset`` (their CF dataset) as NetCDF at ``nc``,
    each atomically; returns the table (a pandas DataFrame)."""
    import pandas as pd

    table = pd.DataFrame(rows)
    with atomic_output(csv) as partial:
        table.to_csv(partial, index=False, float_format=float_format)
    write_atomic(dataset, nc)
    return table


def metrics_table(paths, csv, nc):
    """The metrics of every result file (recomputed from its time series and checked against the stored
    values) as CSV and NetCDF; returns the table as text, with units.  Raises ``ArchiveError``."""
    rows = [metrics_row(path) for path in paths]
    table = write_table(rows, csv, nc, metrics_dataset(rows), float_format="%.6g")
    units = {name: f"{name} [{field.units}]" for name, field in METRICS.items()}
    return table.rename(columns=units).to_string(index=False)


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


def read_section(args, section_name):
    """``(section, source)``: the config section from ``args.config`` (a YAML file) or ``args.section_json``,
    and where it came from (for the messages); raises ``ParameterError``."""
    if args.config:
        return load_yaml(args.config).get(section_name), f"{args.config}: {section_name}"
    try:
        return json.loads(args.section_json), "--section-json"
    except json.JSONDecodeError as err:
        raise ParameterError("--section-json", args.section_json[:80], f"not valid JSON ({err})") from None


def summary_inputs(args, section_name, reader):
    """``(section, grouping, datasets)``: the section, the second value of ``reader(section)`` and
    ``{run: dataset}`` in the section's order; raises ``ParameterError`` or ``ArchiveError``."""
    section, source = read_section(args, section_name)
    runs, grouping = reader(section, source=source)
    datasets = open_results(args.results)
    missing = sorted(set(runs) - set(datasets))
    if missing:
        raise ParameterError("results", missing, f"every run of {section_name} must be given")
    return section, grouping, {name: datasets[name] for name in runs}


def write_summary(args, rows, title, text, column_attrs=None):
    """The table as CSV and NetCDF, and the report section ``text``."""
    write_table(rows, args.csv, args.nc, rows_dataset(rows, title, column_attrs))
    write_text(args.section, text)


def figure_link(args):
    """Path of the figure relative to ``paper_figures/``, where the report is."""
    return os.path.relpath(os.path.abspath(args.figure), os.path.abspath("paper_figures"))


def section_cases(section, source, required):
    """``(case, where, entry)`` of each case of a config section of named cases (validation, peer_deposits):
    the section a non-empty mapping, each entry a mapping holding every key of ``required``; ``where`` names
    the case in messages.  Raises :class:`ParameterError` naming the section, the case or the key."""
    if not isinstance(section, dict) or not section:
        raise ParameterError(source, section, "must be a non-empty mapping case -> " + ", ".join(required))
    for case, entry in section.items():
        where = f"{source}: {case}"
        if not isinstance(entry, dict):
            raise ParameterError(where, entry, "must be a mapping with " + ", ".join(required))
        for key in required:
            if key not in entry:
                raise ParameterError(f"{where}: {key}", None, "is required")
        yield case, where, entry


def summarise_with(summary_table, figure, report_section, title):
    """The ``summarise(args, section, grouping, datasets)`` of :func:`summary_main` for a part whose table
    (``summary_table(datasets, grouping)``), figure (``figure(rows, datasets, grouping, path, dpi)``) and report
    section (``report_section(rows, grouping, figure_path)``) take its runs' grouping: the table, the figure,
    then ``(rows, section text, title, {})``."""
    def summarise(args, section, grouping, datasets):
        rows = summary_table(datasets, grouping)
        figure(rows, datasets, grouping, args.figure, args.dpi)
        return rows, report_section(rows, grouping, figure_link(args)), title, {}
    return summarise


def summary_main(argv, description, section_name, reader, summarise, add_arguments=None):
    """The whole summary script: arguments (``add_arguments(parser)`` adds a part's own), inputs, then
    ``summarise(args, section, grouping, datasets)``, which draws the figure and returns ``(rows, report text,
    table title, column attributes)``.
    Bad input, or an output path that cannot be written, exits with status 2 and a one-line message before
    anything is read or written."""
    import argparse
    import sys

    from solver.io.archive import ArchiveError

    parser = argparse.ArgumentParser(description=description)
    add_summary_arguments(parser, section_name)
    if add_arguments:
        add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        check_outputs({args.csv: CSV_BYTES, args.nc: NETCDF_TABLE_BYTES, args.figure: FIGURE_BYTES,
                       args.section: REPORT_BYTES})
        section, grouping, datasets = summary_inputs(args, section_name, reader)
    except (ArchiveError, ParameterError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:                         # a part's own inputs (summarise reads them) are refused the same way
        rows, text, title, column_attrs = summarise(args, section, grouping, datasets)
    except (ArchiveError, ParameterError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    write_summary(args, rows, title, text, column_attrs)
    print(text)
    return 0

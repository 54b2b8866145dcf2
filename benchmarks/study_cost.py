"""What a run of the study cost, part by part, from the Snakemake `benchmark:` records of its jobs.

Every job writes ``logs/<rule>.tsv``, or ``logs/<rule>/<wildcards>.tsv`` (Snakemake's benchmark record: wall
time ``s``, ``cpu_time``, peak memory ``max_rss``; workflow/rules/common.smk, ``benchmark_of``); the file's
modification time is when the job ended, so ``end - s`` is when it started. A part of the study is a file of
rules in ``workflow/rules/``, and a job belongs to the part of its rule:

- ``paper_scheme``: the paper's numerical scheme on the claims' scenarios (rule ``simulate_paper_scheme``,
  which lives in ``collapse.smk`` beside the default numerics' runs: the one rule named in ``RULE_PARTS``);
- ``mesh_ladders``: the rules of ``mesh_ladders.smk`` (the ladders' runs, their table and maps);
- ``speed_vs_error``: those of ``speed_vs_error.smk`` (the runs of the sweeps, their summary);
- ``hard_cases``: those of ``hard_cases.smk``;
- ``validation``: those of ``validation.smk`` (Lagree's case and the peer's no-slip deposits);
- ``benchmarks``: those of ``benchmarks.smk`` (not part of ``all``);
- ``paper``: every other job (the paper's scenarios, their figures, the metrics, the report, the
  verification layers).

For each part: the jobs, the sum of their wall times (the part's cost on one core), the sum of their CPU
times, the longest job, and the span from the first job's start to the last job's end (parts that run
at the same time overlap). Usage::

    python benchmarks/study_cost.py [--logs logs] [--csv results/study_cost.csv]
"""
from __future__ import annotations

import argparse
import csv
import functools
import os
import re
import sys

PARTS = ("paper", "paper_scheme", "mesh_ladders", "speed_vs_error", "hard_cases", "validation", "benchmarks")
#: Rules whose part is not their file's.
RULE_PARTS = {"simulate_paper_scheme": "paper_scheme"}
#: Parts that are a file of rules, ``workflow/rules/<part>.smk``.
FILE_PARTS = ("mesh_ladders", "speed_vs_error", "hard_cases", "validation", "benchmarks")
#: The files of rules whose jobs are the paper's part (``common.smk`` has no rule).
PAPER_FILES = ("collapse", "figures", "postprocess", "verification", "common")
RULES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "workflow", "rules")


def rules_of(name):
    """The names of the rules of ``workflow/rules/<name>.smk``."""
    with open(os.path.join(RULES, f"{name}.smk")) as handle:
        return re.findall(r"^rule (\w+):", handle.read(), re.M)


@functools.lru_cache(maxsize=None)
def rule_parts():
    """``{rule: part}`` of the rules of each part beyond the paper's: those of ``workflow/rules/<part>.smk``, and
    ``RULE_PARTS``."""
    out = {rule: part for part in FILE_PARTS for rule in rules_of(part)}
    return {**out, **RULE_PARTS}


def part_of(relative_path):
    """The part of the study a benchmark record belongs to, from its path relative to the logs folder (whose first
    name is the job's rule)."""
    head = relative_path.replace(os.sep, "/").split("/")[0]
    rule = head[:-len(".tsv")] if head.endswith(".tsv") else head
    return rule_parts().get(rule, "paper")


def read_records(logs):
    """``[dict(path, part, wall, cpu, rss, end)]`` of every ``*.tsv`` record under ``logs``."""
    records = []
    for folder, _, files in os.walk(logs):
        for name in sorted(files):
            if not name.endswith(".tsv"):
                continue
            path = os.path.join(folder, name)
            with open(path, newline="") as handle:
                rows = list(csv.DictReader(handle, delimiter="\t"))
            if not rows:
                continue
            last = rows[-1]        # a job rerun with --forcerun appends nothing: Snakemake rewrites the record
            relative = os.path.relpath(path, logs)
            records.append(dict(path=relative, part=part_of(relative), wall=float(last["s"]),
                                cpu=float(last["cpu_time"]), rss=float(last["max_rss"]),
                                end=os.path.getmtime(path)))
    return records


def summary(records):
    """``[dict(part, jobs, wall_sum, cpu_sum, longest, longest_job, span)]``, then the whole study (``all``)."""
    out = []
    for part in (*PARTS, "all"):
        mine = [r for r in records if part == "all" or r["part"] == part]
        if not mine:
            continue
        longest = max(mine, key=lambda r: r["wall"])
        span = max(r["end"] for r in mine) - min(r["end"] - r["wall"] for r in mine)
        out.append(dict(part=part, jobs=len(mine), wall_sum=sum(r["wall"] for r in mine),
                        cpu_sum=sum(r["cpu"] for r in mine), longest=longest["wall"],
                        longest_job=longest["path"], span=span))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--logs", default="logs", help="the study's logs folder (default: logs)")
    parser.add_argument("--csv", help="also write the summary to this CSV file")
    args = parser.parse_args(argv)
    if not os.path.isdir(args.logs):
        sys.exit(f"error: {args.logs}: no such folder (run the study first: its jobs write logs/**/*.tsv)")
    rows = summary(read_records(args.logs))
    print(f"{'part':16s} {'jobs':>5s} {'sum of walls (s)':>17s} {'sum of CPU (s)':>15s} {'span (s)':>9s}  longest job")
    for row in rows:
        print(f"{row['part']:16s} {row['jobs']:5d} {row['wall_sum']:17.0f} {row['cpu_sum']:15.0f} "
              f"{row['span']:9.0f}  {row['longest_job']} ({row['longest']:.0f} s)")
    if args.csv:
        os.makedirs(os.path.dirname(args.csv) or ".", exist_ok=True)
        with open(args.csv, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)


if __name__ == "__main__":
    main()

# Scenarios of the config and the helpers the rules share.
import json
import os
import sys

from snakemake.exceptions import WorkflowError


# Shell commands run `python` from the environment that runs Snakemake (the
# project's venv); a software-deployment method (--sdm conda) puts its own first.
envvars:
    "PATH",


_search_path = os.environ["PATH"]
os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + _search_path

# the config's sweeps and figures (none of these modules loads dolfinx); SCENARIOS: the Snakefile's check_config
from solver.errors import ParameterError  # noqa: E402


def scenario_json(wildcards):
    """The full settings of a scenario: a changed entry reruns that scenario only."""
    return json.dumps(SCENARIOS[wildcards.scenario].as_dict(), sort_keys=True)


#: config paper_only: the paper's scenarios, figures and report only (`make paper`): no sweep, hard cases or validation
PAPER_ONLY = bool(config.get("paper_only", False))


def study_part(key):
    """The config section of one part of the study beyond the paper's scenarios, or None (absent, or paper_only)."""
    return None if PAPER_ONLY else config.get(key)


from study.speed_vs_error import sweep_runs  # noqa: E402

try:
    SWEEP_RUNS, _ = sweep_runs(study_part("speed_vs_error")) if study_part("speed_vs_error") is not None else ({}, {})
except ParameterError as err:
    raise WorkflowError(f"invalid configuration, nothing was run: {err}")

from study.hard_cases import hard_case_runs  # noqa: E402

try:
    HARD_RUNS, _ = hard_case_runs(study_part("hard_cases")) if study_part("hard_cases") is not None else ({}, {})
except ParameterError as err:
    raise WorkflowError(f"invalid configuration, nothing was run: {err}")

from study.validation import reference_paths, validation_runs  # noqa: E402

try:
    VALIDATION_RUNS, _ = validation_runs(study_part("validation")) if study_part("validation") is not None else ({}, {})
except ParameterError as err:
    raise WorkflowError(f"invalid configuration, nothing was run: {err}")
VALIDATION_REFERENCES = reference_paths(study_part("validation"))

from study.figures import FIGURES, runs_of  # noqa: E402

#: figure name -> {role: scenario}, for the figures whose runs are in the config (study/figures.py)
PAPER_FIGURES = {f.name: runs for f in FIGURES if (runs := runs_of(f, SCENARIOS))}
DPI = config.get("figures", {}).get("dpi", 150)
CHECKPOINT_EVERY = config.get("checkpoint_every", 300)


def figure_runs(wildcards):
    """The archived runs of one paper figure, by role."""
    return {role: f"results/{name}/collapse.nc" for role, name in PAPER_FIGURES[wildcards.figure].items()}


wildcard_constraints:
    scenario="|".join(SCENARIOS),
    run="|".join(SWEEP_RUNS) or "no_sweep_run",
    hard_run="|".join(HARD_RUNS) or "no_hard_run",
    validation_run="|".join(VALIDATION_RUNS) or "no_validation_run",

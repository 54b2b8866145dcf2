# Scenarios of the config and the helpers the rules share.
import json
import os
import shlex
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


from solver.collapse.config import schema  # noqa: E402


def setting(*keys):
    """A study setting of the config (``setting("figures", "dpi")``), else its ``default`` in
    config/schema.yaml: the schema is the one place a default is written.  A missing section
    (no ``figures:`` at all) gives the defaults of its settings."""
    value, node = config, schema()
    for key in keys:
        node = node["properties"][key]
        value = value.get(key) if isinstance(value, dict) else None
    return node["default"] if value is None else value


# The sections a config may leave out whose settings rules read as config[section][key]
# (verification.smk, benchmarks.smk): each missing setting is filled in with its schema default.
for _section in ("figures", "verification", "benchmark"):
    config[_section] = {key: setting(_section, key) for key in schema()["properties"][_section]["properties"]}


#: config paper_only: the paper's scenarios, figures and report only (`make paper`): no sweep, hard cases or validation
PAPER_ONLY = bool(setting("paper_only"))


def study_part(key):
    """The config section of one part of the study beyond the paper's scenarios, or None (absent, or paper_only)."""
    return None if PAPER_ONLY else config.get(key)


def part_runs(key, runs_of):
    """``{run: Scenario}`` of one part of the study (``runs_of(section)``, e.g. study.hard_cases.hard_case_runs),
    {} without its section; an invalid section stops the workflow before any job runs."""
    section = study_part(key)
    if section is None:
        return {}
    try:
        return runs_of(section)[0]
    except ParameterError as err:
        raise WorkflowError(f"invalid configuration, nothing was run: {err}")


from study.sweeps import sweep_runs  # noqa: E402
from study.hard_cases import hard_case_runs  # noqa: E402
from study.validation import reference_paths, validation_runs  # noqa: E402
from study import peer_deposits  # noqa: E402

SWEEP_RUNS = part_runs("speed_vs_error", sweep_runs)
from study.speed_vs_error import ladder_cases  # noqa: E402
try:
    #: the sweep's cases that take their errors against a mesh ladder of their name
    SWEEP_LADDER_CASES = ladder_cases(study_part("speed_vs_error"), study_part("mesh_ladders")) if SWEEP_RUNS else []
except ParameterError as err:
    raise WorkflowError(f"invalid configuration, nothing was run: {err}")
from study.mesh_ladders import ladder_runs  # noqa: E402
LADDER_RUNS = part_runs("mesh_ladders", lambda section: ladder_runs(section, scenarios=SCENARIOS))
#: the maps of the dissipation (rule mesh_ladder_maps) need the ladders to store states
LADDER_MAPS = bool(LADDER_RUNS and study_part("mesh_ladders").get("snapshot_times"))
from study.mesh_ladders import ladder_subsection  # noqa: E402
#: the ladders of the speed-against-error cases alone (their errors are against those ladders' limits), and their runs
SWEEP_LADDERS = ladder_subsection(study_part("mesh_ladders"), SWEEP_LADDER_CASES) if SWEEP_LADDER_CASES else None
SWEEP_LADDER_RUNS = list(ladder_runs(SWEEP_LADDERS)[0]) if SWEEP_LADDERS else []
HARD_RUNS = part_runs("hard_cases", hard_case_runs)
VALIDATION_RUNS = part_runs("validation", validation_runs)
VALIDATION_REFERENCES = reference_paths(study_part("validation"))
PEER_RUNS = part_runs("peer_deposits", peer_deposits.peer_runs)
PEER_REFERENCES = peer_deposits.reference_paths(study_part("peer_deposits"))
from study.paper_scheme import paper_scheme_runs  # noqa: E402
SCHEME_RUNS = part_runs("paper_scheme", lambda section: paper_scheme_runs(section, SCENARIOS))

from study.figures import BY_NAME, FIGURES, STUDY_FIGURES, runs_of  # noqa: E402

#: figure name -> {role: scenario}, for the figures whose runs are in the config (study/figures.py)
PAPER_FIGURES = {f.name: runs for f in FIGURES if (runs := runs_of(f, SCENARIOS))}
DPI = setting("figures", "dpi")
CHECKPOINT_EVERY = setting("checkpoint_every")


def figure_runs(wildcards):
    """The archived runs of one paper figure, by role."""
    return {role: f"results/{name}/collapse.nc" for role, name in PAPER_FIGURES[wildcards.figure].items()}


wildcard_constraints:
    scenario="|".join(SCENARIOS),
    run="|".join(SWEEP_RUNS) or "no_sweep_run",
    ladder_run="|".join(LADDER_RUNS) or "no_ladder_run",
    hard_run="|".join(HARD_RUNS) or "no_hard_run",
    validation_run="|".join(VALIDATION_RUNS) or "no_validation_run",
    peer_run="|".join(PEER_RUNS) or "no_peer_run",
    scheme_run="|".join(SCHEME_RUNS) or "no_scheme_run",


# The block every job declares besides its work:
# its log and Snakemake's benchmark record (wall time, memory) beside it, the study's software environment, its
# memory and wall time; threads are Snakemake's default, 1 (each job on one core, OMP_NUM_THREADS={threads}).
# tests/pipeline/test_dry_run.py checks that every one declares them all.

#: the software of every job with --sdm conda (a path from workflow/rules/, where the rules are)
STUDY_ENV = "../envs/study.yaml"


def run_scenario(runs, wildcard):
    """The params.scenario of a part's run: the full settings of ``runs[<wildcard>]`` as JSON (a changed
    setting reruns that run only)."""
    return lambda wildcards: json.dumps(runs[wildcards[wildcard]].as_dict(), sort_keys=True)


#: The shell command of a part's run (params scenario, checkpoint, checkpoint_every; output nc): a failure is
#: archived as the result (stop_reason 'failed: ...'); an interrupted run resumes from its checkpoint.
SIMULATE_RUN = ("OMP_NUM_THREADS={threads} python workflow/scripts/simulate_collapse.py --scenario-json "
                "{params.scenario:q} --keep-failed --checkpoint {params.checkpoint} --checkpoint-every "
                "{params.checkpoint_every} --out {output.nc} > {log} 2>&1")


def log_of(rule, *wildcards):
    """The log of a job of ``rule``: ``logs/<rule>.log``, or ``logs/<rule>/{<wildcard>}.log`` for a rule with
    wildcards (``log_of("mesh_column", "scenario")``: ``logs/mesh_column/{scenario}.log``)."""
    return _job_record(rule, wildcards) + ".log"


def benchmark_of(rule, *wildcards):
    """Snakemake's benchmark record of the same job, beside its log: ``logs/<rule>[/{<wildcard>}].tsv``."""
    return _job_record(rule, wildcards) + ".tsv"


def _job_record(rule, wildcards):
    return os.path.join("logs", rule, *(f"{{{name}}}" for name in wildcards))


#: memory (MB) and wall time (minutes) of a job by its kind; SLURM gets them as --mem and --time
JOB_KINDS = {
    "small": {"mem_mb": 2000, "runtime": 10},         # a mesh, a table or a figure of the metrics
    "figures": {"mem_mb": 3000, "runtime": 10},       # figures and summaries of several runs, the report
    "benchmark": {"mem_mb": 4000, "runtime": 30},
    "simulation": {"mem_mb": 6000, "runtime": 120},
}


def resources_of(kind, **changed):
    """``resources: **resources_of("simulation", runtime=180)``: the memory and wall time of a job of this kind
    (JOB_KINDS), with what the rule changes of them."""
    if kind not in JOB_KINDS:
        raise WorkflowError(f"workflow/rules/common.smk: resources_of({kind!r}): no such kind of job "
                            f"(JOB_KINDS: {', '.join(JOB_KINDS)})")
    unknown = sorted(set(changed) - set(JOB_KINDS[kind]))
    if unknown:
        raise WorkflowError(f"workflow/rules/common.smk: resources_of({kind!r}, {unknown[0]}=...): "
                            f"only {' and '.join(JOB_KINDS[kind])} can be changed")
    return {**JOB_KINDS[kind], **changed}


# Snakemake's report (`snakemake --report report.html`, `make report`): every figure in its category with its
# caption (study/figures.py; workflow/report/caption.rst renders the job's params.caption), and a description
# page (workflow/report/workflow.rst) with the code version and the config, which Snakemake renders with the
# config alone: the code version goes in with it, under a key no rule reads (check_config refuses it in a file).
report: "../report/workflow.rst"


from solver.io.archive import code_version  # noqa: E402

config["code_version"] = code_version()


#: the categories of the report's figures, in the order of its menu (which sorts them by name: hence numbered)
REPORT_CATEGORIES = ("Paper figures", "Verification", "Speed against error", "Convergence", "Hard cases", "Validation")


def report_figure(path, category):
    """A figure output, in Snakemake's report under ``category`` (REPORT_CATEGORIES), captioned by its job's
    ``params.caption``."""
    if category not in REPORT_CATEGORIES:
        raise WorkflowError(f"workflow/rules/common.smk: report_figure({path!r}, {category!r}): no such category "
                            f"(REPORT_CATEGORIES: {', '.join(REPORT_CATEGORIES)})")
    number = REPORT_CATEGORIES.index(category) + 1
    return report(path, caption="../report/caption.rst", category=f"{number}. {category}")

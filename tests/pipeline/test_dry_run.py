"""What Snakemake plans (dry runs, nothing simulated): a deleted archive is rerun; a config's syntax error is located.

The tree is copied to a temporary folder; the outputs of the quick config
are empty files marked up to date with ``snakemake --touch``, so a dry run
sees a finished study in a second instead of simulating one.
"""
import os
import re
import shutil
import subprocess
import sys

import pytest

from declared_rules import declared_rules

pytestmark = pytest.mark.pipeline

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SNAKEMAKE = os.path.join(os.path.dirname(sys.executable), "snakemake")
ENV = {**os.environ, "PYTHONPATH": ROOT}
QUICK = ["--configfile", "config/quick.yaml"]
#: a flow mapping left open on line 3: the parser stops at line 4, column 4
BROKEN = "scenarios:\n  # one scenario\n  a: {dt: 1.0e-3\n  b: {}\nverification: {ny: 4, increment_tol: 1.0e-3}\n"


def snakemake(workdir, *args):
    return subprocess.run([SNAKEMAKE, *args], cwd=workdir, capture_output=True, text=True, env=ENV, timeout=300)


def job_counts(output):
    """``{rule: count}`` from the job-stats table of a dry run."""
    table = output.split("Job stats:")[1] if "Job stats:" in output else ""
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M) if m.group(1) != "total"}


def copy_tree(folder):
    for item in ("Snakefile", "workflow", "config", "benchmarks"):
        src = os.path.join(ROOT, item)
        (shutil.copytree if os.path.isdir(src) else shutil.copy)(src, folder / item)
    return folder


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A copy of the tree whose quick-config outputs all exist and are up to date (empty files)."""
    work = copy_tree(tmp_path_factory.mktemp("finished"))
    dry = snakemake(work, "-n", *QUICK)
    assert dry.returncode == 0, dry.stderr[-2000:]
    outputs = {path.strip() for line in (dry.stdout + dry.stderr).splitlines() if line.startswith("    output: ")
               for path in line[len("    output: "):].split(",")}
    for path in outputs:
        (work / path).parent.mkdir(parents=True, exist_ok=True)
        (work / path).touch()
    touched = snakemake(work, "-j1", "--touch", *QUICK)        # mtimes in the order of the rules
    assert touched.returncode == 0, touched.stderr[-2000:]
    assert "Nothing to be done" in snakemake(work, "-n", *QUICK).stdout
    return work


@pytest.mark.parametrize("archive, producer", [
    ("results/mu_i_theta0/collapse.nc", "simulate_collapse"),
    ("results/speed_vs_error/eta1_theta0_h20mm-40mm_dt2ms_it10_fixed/collapse.nc", "simulate_sweep_run"),
    ("results/hard_cases/hard_adherence/collapse.nc", "simulate_hard_case"),
])
def test_a_deleted_archive_under_newer_tables_is_simulated_again(finished, archive, producer):
    saved = (finished / archive).read_bytes()
    (finished / archive).unlink()
    try:
        dry = snakemake(finished, "-n", *QUICK)
    finally:
        (finished / archive).write_bytes(saved)
        snakemake(finished, "-j1", "--touch", *QUICK)
    assert dry.returncode == 0, dry.stderr[-2000:]
    counts = job_counts(dry.stdout + dry.stderr)
    assert counts[producer] == 1 and f"Missing output files: {archive}" in dry.stdout
    assert counts["all"] == 1 and len(counts) > 2              # and what reads it is redrawn
    assert "mesh_column" not in counts                         # its mesh is still there


def test_paper_only_plans_the_papers_scenarios_figures_and_report_alone(tmp_path):
    """`make paper` (config paper_only): the 11 scenarios, 21 figures and the report; no other part of the study."""
    work = copy_tree(tmp_path)
    plans = {plan: snakemake(work, "-n", *extra) for plan, extra in (
        ("paper", ("--config", "paper_only=True")),                       # `make paper`: over config/config.yaml
        ("quick paper", (*QUICK, "--config", "paper_only=True")), ("all", QUICK))}
    assert all(plan.returncode == 0 for plan in plans.values()), {k: p.stderr[-800:] for k, p in plans.items()}
    counts = {name: job_counts(plan.stdout + plan.stderr) for name, plan in plans.items()}
    assert counts["quick paper"] == counts["paper"]                        # the same 11 scenarios, other meshes
    assert counts["paper"]["simulate_collapse"] == 11 and counts["paper"]["paper_figure"] == 21
    assert counts["paper"]["reproduction_report"] == 1
    others = ("simulate_sweep_run", "simulate_hard_case", "simulate_validation", "speed_vs_error", "hard_cases",
              "validation", "simulate_peer", "peer_deposits", "simulate_ladder_run", "mesh_ladders", "well_posedness")
    assert [rule for rule in others if rule in counts["paper"]] == []
    assert all(counts["all"][rule] >= 1 for rule in others)                  # the whole study has them


def test_a_syntax_error_in_the_default_config_names_the_file_line_and_column(tmp_path):
    work = copy_tree(tmp_path)
    (work / "config" / "config.yaml").write_text(BROKEN)
    run = snakemake(work, "-n")
    assert run.returncode != 0
    assert ("invalid configuration, nothing was run: config/config.yaml, line 4, column 4 = 'b: {}': "
            "not valid YAML") in run.stdout + run.stderr


def test_a_syntax_error_in_a_configfile_gets_snakemakes_message_and_verbose_locates_it(tmp_path):
    """Snakemake parses a --configfile before the Snakefile runs: docs/pipeline.md documents what it prints."""
    (tmp_path / "bad.yaml").write_text(BROKEN)
    run = snakemake(tmp_path, "-n", "--snakefile", os.path.join(ROOT, "Snakefile"), "--configfile", "bad.yaml")
    assert run.returncode != 0 and "Config file is not valid JSON or YAML" in run.stdout + run.stderr
    verbose = snakemake(tmp_path, "-n", "--verbose", "--snakefile", os.path.join(ROOT, "Snakefile"),
                        "--configfile", "bad.yaml")
    assert 'in "bad.yaml", line 4, column 4' in verbose.stdout + verbose.stderr
    listed = subprocess.run([sys.executable, "-m", "solver", "list", "bad.yaml"], cwd=tmp_path, capture_output=True,
                            text=True, env=ENV, timeout=120)
    assert listed.returncode == 2 and "bad.yaml, line 4, column 4 = 'b: {}': not valid YAML" in listed.stderr


ONLY_SCENARIOS = "scenarios:\n  mine: {law: constant, h_min: 0.02, h_max: 0.04, t_max: 0.05, snapshot_times: [0.05]}\n"


def test_a_config_with_only_scenarios_plans_with_the_schemas_defaults(tmp_path):
    """figures, verification and benchmark are optional sections: their settings take the schema's defaults."""
    work = copy_tree(tmp_path)
    (work / "only.yaml").write_text(ONLY_SCENARIOS)
    run = snakemake(work, "-n", "-p", "--configfile", "only.yaml")
    assert run.returncode == 0, run.stderr[-2000:]
    counts = job_counts(run.stdout + run.stderr)
    assert counts["simulate_collapse"] == 1 and counts["mesh_column"] == 1 and counts["reproduction_report"] == 1
    assert "--dpi 150" in run.stdout + run.stderr                   # figures.dpi's default in config/schema.yaml


def test_a_scenario_named_twice_in_a_configfile_is_refused_with_both_lines(tmp_path):
    """Snakemake's loader keeps the last of two equal keys; the Snakefile reads the file again and refuses it."""
    work = copy_tree(tmp_path)
    (work / "twice.yaml").write_text(ONLY_SCENARIOS + "  mine: {law: mu_i}\n")
    run = snakemake(work, "-n", "--configfile", "twice.yaml")
    assert run.returncode != 0
    text = run.stdout + run.stderr
    assert "invalid configuration, nothing was run: " in text and "twice.yaml, line 3 = 'mine': key given twice" in text
    assert "(first on line 2)" in text


def test_every_job_is_given_every_setting_of_its_scenario(tmp_path):
    """The params of a simulation job are every setting, defaults included: a default that changes changes the
    params, and Snakemake reruns the job (its params trigger)."""
    import json
    import shlex

    from solver.collapse.scenario import Scenario

    work = copy_tree(tmp_path)
    (work / "only.yaml").write_text(ONLY_SCENARIOS)
    run = snakemake(work, "-n", "-p", "--configfile", "only.yaml")
    assert run.returncode == 0, run.stderr[-2000:]
    commands = [line for line in (run.stdout + run.stderr).splitlines() if "simulate_collapse.py" in line]
    words = shlex.split(commands[0].split("python ", 1)[1])
    given = json.loads(words[words.index("--scenario-json") + 1])
    assert set(given) == set(Scenario.defaults())
    assert given["law"] == "constant" and given["accelerator"] == Scenario.defaults()["accelerator"]


def undeclared(rules):
    """What the rules that run a command leave out of the block every job declares (workflow/rules/common.smk):
    its log and Snakemake's benchmark record beside it (``logs/<rule>[/{<wildcard>}]`` .log and .tsv), the
    study's environment, its memory and wall time; one line per omission, naming the rule."""
    missing = []
    for name, rule in rules.items():
        if not rule["runs"]:
            continue
        stem = "/".join(["logs", name, *(f"{{{wildcard}}}" for wildcard in rule["wildcards"])])
        if rule["log"] != [stem + ".log"]:
            missing.append(f"{name}: log {rule['log']}, not [{stem}.log]")
        if rule["benchmark"] != stem + ".tsv":
            missing.append(f"{name}: benchmark {rule['benchmark']}, not {stem}.tsv")
        if rule["conda"] != "../envs/study.yaml":
            missing.append(f"{name}: conda {rule['conda']}, not ../envs/study.yaml")
        missing += [f"{name}: no {key}" for key in ("mem_mb", "runtime") if not (rule[key] or 0) > 0]
    return missing


BARE_RULE = 'rule bare:\n    output:\n        "results/bare.txt",\n    shell:\n        "touch {output}"\n'


def test_every_rule_declares_its_log_benchmark_environment_memory_and_time(tmp_path):
    """As Snakemake loads them (every rule file), with the default config; a rule added bare is caught."""
    work = copy_tree(tmp_path)
    rules = declared_rules(work)
    assert len(rules) >= 18 and {"simulate_collapse", "paper_figure", "profile_collapse", "validation"} <= set(rules)
    assert undeclared(rules) == []
    assert rules["simulate_hard_case"]["runtime"] == 240 and rules["mesh_column"]["mem_mb"] == 2000  # per rule
    with open(work / "workflow" / "rules" / "verification.smk", "a") as handle:
        handle.write("\n\n" + BARE_RULE)
    assert undeclared(declared_rules(work)) == ["bare: log [], not [logs/bare.log]",
                                                "bare: benchmark None, not logs/bare.tsv",
                                                "bare: conda None, not ../envs/study.yaml",
                                                "bare: no mem_mb", "bare: no runtime"]


def test_a_rule_asking_for_an_unknown_kind_of_job_is_refused_naming_it(tmp_path):
    work = copy_tree(tmp_path)
    rules = work / "workflow" / "rules" / "postprocess.smk"
    rules.write_text(rules.read_text().replace('resources_of("small")', 'resources_of("huge")'))
    run = snakemake(work, "-n")
    assert run.returncode != 0
    text = run.stdout + run.stderr
    assert ("workflow/rules/common.smk: resources_of('huge'): no such kind of job (JOB_KINDS: small, figures, "
            "benchmark, simulation)") in text
    assert 'rules/postprocess.smk", line ' in text                     # where the rule asks for it

"""What each rule of the workflow declares, read from Snakemake's own workflow object (no job planned or run).

Loading a Snakefile changes the working directory and the environment (workflow/rules/common.smk puts the venv
on PATH), so the workflow is loaded in a child process, which prints the declarations as JSON.
"""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

#: the child: Snakemake's API loads the Snakefile of its working directory (snakemake.api.WorkflowApi; its
#: loaded workflow is the private ``_workflow``, as `snakemake --list-rules` uses it)
READ = r"""
import json, sys
from pathlib import Path
from snakemake.api import SnakemakeApi
from snakemake.io import strip_wildcard_constraints
from snakemake.settings.types import ConfigSettings, OutputSettings, ResourceSettings

def value(resources, name):
    resource = resources.get(name)
    return None if resource is None or resource.is_evaluable() else resource.value

with SnakemakeApi(OutputSettings()) as api:
    workflow = api.workflow(ResourceSettings(), ConfigSettings(configfiles=[Path(f) for f in sys.argv[1:]]),
                            snakefile=Path("Snakefile"))._workflow
    print(json.dumps({rule.name: dict(
        runs=not rule.norun,
        log=[strip_wildcard_constraints(str(path)) for path in rule.log],
        benchmark=strip_wildcard_constraints(str(rule.benchmark)) if rule.benchmark else None,
        conda=str(rule.conda_env) if rule.conda_env else None,
        wildcards=sorted(rule.wildcard_names),
        threads=value(rule.resources, "_cores"),
        mem_mb=value(rule.resources, "mem_mb"),
        runtime=value(rule.resources, "runtime"),
    ) for rule in workflow.rules}))
"""


def declared_rules(workdir, *configfiles):
    """``{rule: dict(runs, log, benchmark, conda, wildcards, threads, mem_mb, runtime)}`` of the workflow in
    ``workdir`` (its Snakefile, with ``configfiles`` if given); ``runs`` is False for a rule without a command
    (``all``)."""
    child = subprocess.run([sys.executable, "-c", READ, *configfiles], cwd=workdir, capture_output=True, text=True,
                           env={**os.environ, "PYTHONPATH": ROOT}, timeout=300)
    assert child.returncode == 0, f"{workdir}/Snakefile did not load: {child.stderr[-2000:]}"
    return json.loads(child.stdout.strip().splitlines()[-1])

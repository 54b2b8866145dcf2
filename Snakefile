# Reproduction study of Ionescu, Mangeney, Bouchut & Roche (2015), J. Non-Newtonian Fluid Mech. 219.
# `snakemake -j2` runs every scenario of config/config.yaml and regenerates the figures;
# rules: workflow/rules/*.smk (mesh -> simulate -> metrics -> figures), scripts: workflow/scripts/.
from snakemake.utils import min_version, validate

min_version("9.0")

import os

from snakemake.exceptions import WorkflowError
from solver.errors import ParameterError
from solver.collapse.config import check_config, read_config_file

# Every config file is read again by solver.collapse.config.read_config_file (solver.yamlfile) first:
# a syntax error is then reported with the file, the line and the column (Snakemake's own message
# names neither), and what Snakemake's loader accepts silently is refused naming the line: a key or
# a scenario name given twice (it keeps the last one), an alias bomb (the check below would walk it).
# A --configfile is parsed by Snakemake before this file runs, so its syntax errors and undecodable
# bytes get Snakemake's message (docs/pipeline.md: The pipeline).
try:
    for _path in workflow.configfiles or ["config/config.yaml"]:
        if os.path.exists(_path):  # a missing one: Snakemake's own message below
            read_config_file(_path)
except ParameterError as err:
    raise WorkflowError(f"invalid configuration, nothing was run: {err}")

# A config given with --configfile replaces this one (it is not merged into it,
# so a small config does not inherit the full study's scenarios); values given with --config
# (`--config paper_only=True`) are applied over either.
if not workflow.configfiles:

    configfile: "config/config.yaml"


# The one check of every entry point (solver.collapse.config.check_config, as `python -m solver run`):
# numbers such as 1e-3 made numbers (Snakemake's YAML 1.1 loader reads them as strings), NaN and
# infinity refused, the schema, the rules between keys; each message a line or two naming the key.
try:
    SCENARIOS = check_config(config, source=", ".join(map(str, workflow.configfiles)) or "config", study=True)
except ParameterError as err:
    raise WorkflowError(f"invalid configuration, nothing was run: {err}")
validate(config, "config/schema.yaml", set_default=False)  # Snakemake's own check (passes after the above)


include: "workflow/rules/common.smk"
include: "workflow/rules/collapse.smk"
include: "workflow/rules/postprocess.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/verification.smk"
include: "workflow/rules/benchmarks.smk"
include: "workflow/rules/speed_vs_error.smk"
include: "workflow/rules/mesh_ladders.smk"
include: "workflow/rules/hard_cases.smk"
include: "workflow/rules/validation.smk"


# The archives are targets themselves: Snakemake rebuilds a missing file only when a target or a job
# that has to run needs it, so without them a deleted collapse.nc under newer tables and figures
# would give "Nothing to be done". With them, deleting one reruns that simulation and what reads it.
rule all:
    default_target: True
    input:
        expand("results/{scenario}/collapse.nc", scenario=SCENARIOS),
        expand("results/speed_vs_error/{run}/collapse.nc", run=SWEEP_RUNS),
        expand("results/mesh_ladders/{ladder_run}/collapse.nc", ladder_run=LADDER_RUNS),
        expand("results/hard_cases/{hard_run}/collapse.nc", hard_run=HARD_RUNS),
        expand("results/validation/{validation_run}/collapse.nc", validation_run=VALIDATION_RUNS),
        expand("results/peer_deposits/{peer_run}/collapse.nc", peer_run=PEER_RUNS),
        expand("results/paper_scheme/{scheme_run}/collapse.nc", scheme_run=SCHEME_RUNS),
        "results/metrics.csv",
        "results/metrics.nc",
        "paper_figures/deposits.png",
        expand("paper_figures/{figure}.png", figure=PAPER_FIGURES),
        "paper_figures/REPORT.md",
        "paper_figures/verification_layers.png",
        "results/verification/layers.csv",
        ["paper_figures/speed_vs_error.png", "results/speed_vs_error/table.nc"] if SWEEP_RUNS else [],
        ["paper_figures/mesh_ladders.png", "results/mesh_ladders/table.nc"] if LADDER_RUNS else [],
        ["paper_figures/mesh_ladder_maps.png"] if LADDER_MAPS else [],
        [] if PAPER_ONLY else ["paper_figures/well_posedness.png", "results/well_posedness/table.nc"],
        ["paper_figures/hard_cases.png", "results/hard_cases/table.nc"] if HARD_RUNS else [],
        ["paper_figures/validation.png", "results/validation/table.nc"] if VALIDATION_RUNS else [],
        ["paper_figures/peer_deposits.png", "results/peer_deposits/table.nc"] if PEER_RUNS else [],

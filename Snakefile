# Reproduction study of Ionescu, Mangeney, Bouchut & Roche (2015), J. Non-Newtonian Fluid Mech. 219.
# `snakemake -j2` runs every scenario of config/config.yaml and regenerates the figures;
# rules: workflow/rules/*.smk (mesh -> simulate -> metrics -> figures), scripts: workflow/scripts/.
from snakemake.utils import min_version, validate

min_version("9.0")


# A config given with --configfile replaces this one (it is not merged into it,
# so a small config does not inherit the full study's scenarios).
if not config:

    configfile: "config/config.yaml"


# The one check of every entry point (solver.collapse.config.check_config, as `python -m solver run`):
# numbers such as 1e-3 made numbers (Snakemake's YAML 1.1 loader reads them as strings), NaN and
# infinity refused, the schema, the rules between keys; each message a line or two naming the key.
from snakemake.exceptions import WorkflowError
from solver.errors import ParameterError
from solver.collapse.config import check_config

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
include: "workflow/rules/hard_cases.smk"


rule all:
    default_target: True
    input:
        "results/metrics.csv",
        "results/metrics.nc",
        "paper_figures/deposits.png",
        expand("paper_figures/{figure}.png", figure=PAPER_FIGURES),
        "paper_figures/REPORT.md",
        "paper_figures/verification_layers.png",
        "results/verification/layers.csv",
        ["paper_figures/speed_vs_error.png", "results/speed_vs_error/table.nc"] if SWEEP_RUNS else [],
        ["paper_figures/hard_cases.png", "results/hard_cases/table.nc"] if HARD_RUNS else [],

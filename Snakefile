# Reproduction study of Ionescu, Mangeney, Bouchut & Roche (2015).
# `snakemake -j2` regenerates every figure; rules live in workflow/rules/.
import sys

from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


validate(config, "config/schema.yaml")

PYTHON = sys.executable


include: "workflow/rules/verification.smk"
include: "workflow/rules/benchmarks.smk"


rule all:
    default_target: True
    input:
        "paper_figures/verification_layers.png",
        "results/verification/layers.csv",

# Validation against independent references (study/validation.py): each case of config["validation"]
# on each of its meshes, then the comparison, the figure and the report section.


rule simulate_validation:
    """One validation run (meshed in the run; a failure is archived as a result, stop_reason 'failed: ...')."""
    output:
        nc="results/validation/{validation_run}/collapse.nc",
    params:
        scenario=run_scenario(VALIDATION_RUNS, "validation_run"),
        checkpoint="results/validation/{validation_run}/checkpoint.npz",
        checkpoint_every=CHECKPOINT_EVERY,
    log:
        log_of("simulate_validation", "validation_run"),
    benchmark:
        benchmark_of("simulate_validation", "validation_run")
    conda:
        STUDY_ENV
    resources:
        **resources_of("simulation"),
    shell:
        SIMULATE_RUN


rule validation:
    """Every validation run against its reference: the table, the figure, the report section."""
    input:
        nc=expand("results/validation/{validation_run}/collapse.nc", validation_run=VALIDATION_RUNS),
        references=VALIDATION_REFERENCES,
    output:
        csv="results/validation/table.csv",
        nc="results/validation/table.nc",
        png=report_figure("paper_figures/validation.png", "Validation"),
        section="results/validation/section.md",
    params:
        caption=STUDY_FIGURES["validation"],
        section=json.dumps(config.get("validation", {})),
        dpi=DPI,
    log:
        log_of("validation"),
    benchmark:
        benchmark_of("validation")
    conda:
        STUDY_ENV
    resources:
        **resources_of("figures"),
    shell:
        "python workflow/scripts/validation.py --section-json {params.section:q} --csv {output.csv} "
        "--nc {output.nc} --figure {output.png} --section {output.section} --dpi {params.dpi} {input.nc} > {log} 2>&1"


rule simulate_peer:
    """One run of a peer comparison (study/peer_deposits.py; a failure is archived as a result)."""
    output:
        nc="results/peer_deposits/{peer_run}/collapse.nc",
    params:
        scenario=run_scenario(PEER_RUNS, "peer_run"),
        checkpoint="results/peer_deposits/{peer_run}/checkpoint.npz",
        checkpoint_every=CHECKPOINT_EVERY,
    log:
        log_of("simulate_peer", "peer_run"),
    benchmark:
        benchmark_of("simulate_peer", "peer_run")
    conda:
        STUDY_ENV
    resources:
        **resources_of("simulation"),
    shell:
        SIMULATE_RUN


rule peer_deposits:
    """Every peer comparison: the table, the figure of the deposits, the report section."""
    input:
        nc=expand("results/peer_deposits/{peer_run}/collapse.nc", peer_run=PEER_RUNS),
        references=PEER_REFERENCES,
    output:
        csv="results/peer_deposits/table.csv",
        nc="results/peer_deposits/table.nc",
        png=report_figure("paper_figures/peer_deposits.png", "Validation"),
        section="results/peer_deposits/section.md",
    params:
        caption=STUDY_FIGURES["peer_deposits"],
        # a function: the section holds the braces of {law} and {level}, which Snakemake would expand
        section=lambda wildcards: json.dumps(config.get("peer_deposits", {})),
        dpi=DPI,
    log:
        log_of("peer_deposits"),
    benchmark:
        benchmark_of("peer_deposits")
    conda:
        STUDY_ENV
    resources:
        **resources_of("figures"),
    shell:
        "python workflow/scripts/validation.py --part peer_deposits --section-json {params.section:q} --csv {output.csv} "
        "--nc {output.nc} --figure {output.png} --section {output.section} --dpi {params.dpi} {input.nc} > {log} 2>&1"

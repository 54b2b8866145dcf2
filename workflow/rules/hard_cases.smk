# Numerical stability on hard cases (study/hard_cases.py): each case of config["hard_cases"]
# on the base mesh and on the refined one, then the checks, the figure and the report section.


rule simulate_hard_case:
    """One hard-case run (meshed in the run; a failure is archived as a result, stop_reason 'failed: ...')."""
    output:
        nc="results/hard_cases/{hard_run}/collapse.nc",
    params:
        scenario=run_scenario(HARD_RUNS, "hard_run"),
        checkpoint="results/hard_cases/{hard_run}/checkpoint.npz",
        checkpoint_every=CHECKPOINT_EVERY,
    log:
        log_of("simulate_hard_case", "hard_run"),
    benchmark:
        benchmark_of("simulate_hard_case", "hard_run")
    conda:
        STUDY_ENV
    resources:
        **resources_of("simulation", runtime=240),
    shell:
        SIMULATE_RUN


rule hard_cases:
    """Checks of every hard-case run (completed, finite, mass, energy), change under refinement, figure, section."""
    input:
        nc=expand("results/hard_cases/{hard_run}/collapse.nc", hard_run=HARD_RUNS),
    output:
        csv="results/hard_cases/table.csv",
        nc="results/hard_cases/table.nc",
        png=report_figure("paper_figures/hard_cases.png", "Hard cases"),
        section="results/hard_cases/section.md",
    params:
        caption=STUDY_FIGURES["hard_cases"],
        section=json.dumps(config.get("hard_cases", {})),  # in config order: the table follows it
        dpi=DPI,
    log:
        log_of("hard_cases"),
    benchmark:
        benchmark_of("hard_cases")
    conda:
        STUDY_ENV
    resources:
        **resources_of("figures"),
    shell:
        "python workflow/scripts/hard_cases.py --section-json {params.section:q} --csv {output.csv} "
        "--nc {output.nc} --figure {output.png} --section {output.section} --dpi {params.dpi} {input.nc} > {log} 2>&1"

# Metrics of every scenario, recomputed from the archived time series.


rule metrics_table:
    """r_f, h_f, t_f, mass drift, steps, ALG iterations and wall time of every scenario (CSV and NetCDF)."""
    input:
        nc=expand("results/{scenario}/collapse.nc", scenario=SCENARIOS),
    output:
        csv="results/metrics.csv",
        nc="results/metrics.nc",
    log:
        log_of("metrics_table"),
    benchmark:
        benchmark_of("metrics_table")
    conda:
        STUDY_ENV
    resources:
        **resources_of("small"),
    shell:
        "python workflow/scripts/metrics_table.py --csv {output.csv} --nc {output.nc} {input.nc} > {log} 2>&1"


rule well_posedness:
    """Where each scenario's run is ill-posed (study/ill_posed_runs.py): the table, the figure, the report section."""
    input:
        nc=expand("results/{scenario}/collapse.nc", scenario=SCENARIOS),
    output:
        csv="results/well_posedness/table.csv",
        nc="results/well_posedness/table.nc",
        png=report_figure("paper_figures/well_posedness.png", "Convergence"),
        section="results/well_posedness/section.md",
    params:
        caption=STUDY_FIGURES["well_posedness"],
        dpi=DPI,
    log:
        log_of("well_posedness"),
    benchmark:
        benchmark_of("well_posedness")
    conda:
        STUDY_ENV
    resources:
        **resources_of("figures"),
    shell:
        "python workflow/scripts/well_posedness.py --csv {output.csv} --nc {output.nc} --figure {output.png} "
        "--section {output.section} --dpi {params.dpi} {input.nc} > {log} 2>&1"

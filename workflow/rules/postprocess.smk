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

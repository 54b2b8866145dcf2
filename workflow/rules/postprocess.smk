# Metrics of every scenario, recomputed from the archived time series.


rule metrics_table:
    """r_f, h_f, t_f, mass drift, steps, ALG iterations and wall time of every scenario (CSV and NetCDF)."""
    input:
        nc=expand("results/{scenario}/collapse.nc", scenario=SCENARIOS),
    output:
        csv="results/metrics.csv",
        nc="results/metrics.nc",
    log:
        "logs/metrics_table.log",
    benchmark:
        "logs/metrics_table.tsv"
    conda:
        "../envs/study.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    shell:
        "python workflow/scripts/metrics_table.py --csv {output.csv} --nc {output.nc} {input.nc} > {log} 2>&1"

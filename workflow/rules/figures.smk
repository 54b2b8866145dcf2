# Figures, drawn from the archived NetCDF results only (restyling never reruns a simulation).


rule deposits_figure:
    """Final deposits h(x) of every scenario, one panel per slope, with r_f and h_f marked."""
    input:
        nc=expand("results/{scenario}/collapse.nc", scenario=SCENARIOS),
    output:
        png="paper_figures/deposits.png",
    params:
        dpi=config.get("figures", {}).get("dpi", 150),
    log:
        "logs/deposits_figure.log",
    benchmark:
        "results/benchmarks/deposits_figure.tsv"
    conda:
        "../envs/study.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    shell:
        "python workflow/scripts/deposits_figure.py --dpi {params.dpi} "
        "--out {output.png} {input.nc} > {log} 2>&1"

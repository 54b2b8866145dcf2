rule benchmark_alg_core:
    """Factorisation, back-substitution and ALG-iteration timings; iterations against r."""
    output:
        "results/benchmarks/alg_core.csv",
    params:
        python=PYTHON,
        nx=config["benchmark"]["nx"],
        ny=config["benchmark"]["ny"],
    log:
        "logs/benchmark_alg_core.log",
    benchmark:
        "results/benchmarks/benchmark_alg_core.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        "OMP_NUM_THREADS={threads} {params.python} benchmarks/alg_core.py --nx {params.nx} --ny {params.ny} "
        "--out {output} > {log} 2>&1"

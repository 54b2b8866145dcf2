rule benchmark_alg_core:
    """Factorisation, back-substitution and ALG-iteration timings; iterations against r."""
    output:
        "results/benchmarks/alg_core.csv",
    params:
        nx=config["benchmark"]["nx"],
        ny=config["benchmark"]["ny"],
    log:
        "logs/benchmark_alg_core.log",
    benchmark:
        "results/benchmarks/benchmark_alg_core.tsv"
    conda:
        "../envs/study.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        "OMP_NUM_THREADS={threads} python benchmarks/alg_core.py --nx {params.nx} --ny {params.ny} "
        "--out {output} > {log} 2>&1"


rule benchmark_collapse_paper:
    """The paper's horizontal collapse at paper resolution, release to rest, one core."""
    output:
        "results/benchmarks/collapse_paper_{law}.json",
    wildcard_constraints:
        law="constant|mu_i",
    params:
    log:
        "logs/benchmark_collapse_paper_{law}.log",
    benchmark:
        "results/benchmarks/benchmark_collapse_paper_{law}.tsv"
    conda:
        "../envs/study.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        "OMP_NUM_THREADS={threads} python benchmarks/collapse_paper.py --law {wildcards.law} "
        "--out {output} > {log} 2>&1"

rule benchmark_alg_core:
    """Factorisation, back-substitution and ALG-iteration timings; iterations against r."""
    output:
        "results/benchmarks/alg_core.csv",
    params:
        nx=config["benchmark"]["nx"],
        ny=config["benchmark"]["ny"],
    log:
        log_of("benchmark_alg_core"),
    benchmark:
        benchmark_of("benchmark_alg_core")
    conda:
        STUDY_ENV
    resources:
        **resources_of("benchmark"),
    shell:
        "OMP_NUM_THREADS={threads} python benchmarks/alg_core.py --nx {params.nx} --ny {params.ny} "
        "--out {output} > {log} 2>&1"


rule benchmark_collapse_paper:
    """The paper's horizontal collapse at paper resolution, release to rest, one core."""
    output:
        "results/benchmarks/collapse_paper_{law}.json",
    wildcard_constraints:
        law="constant|mu_i",
    log:
        log_of("benchmark_collapse_paper", "law"),
    benchmark:
        benchmark_of("benchmark_collapse_paper", "law")
    conda:
        STUDY_ENV
    resources:
        **resources_of("benchmark"),
    shell:
        "OMP_NUM_THREADS={threads} python benchmarks/collapse_paper.py --law {wildcards.law} "
        "--out {output} > {log} 2>&1"


rule profile_collapse:
    """cProfile of a whole collapse run (release to rest): time by category, linear algebra against the rest."""
    output:
        "results/benchmarks/profile_{law}.json",
    wildcard_constraints:
        law="constant|mu_i",
    log:
        log_of("profile_collapse", "law"),
    benchmark:
        benchmark_of("profile_collapse", "law")
    conda:
        STUDY_ENV
    resources:
        **resources_of("benchmark", runtime=60),
    shell:
        "OMP_NUM_THREADS={threads} python benchmarks/profile_collapse.py --law {wildcards.law} --h-min 0.0033 "
        "--h-max 0.01 --t-max 2.0 --out {output} > {log} 2>&1"


rule benchmark_nonlinear_solvers:
    """Plain ALG2 against ALG2 with Nesterov's extrapolation on the same time steps of the collapse (iterations, wall, answer)."""
    output:
        "results/benchmarks/nonlinear_solvers_{law}.csv",
    wildcard_constraints:
        law="constant|mu_i",
    log:
        log_of("benchmark_nonlinear_solvers", "law"),
    benchmark:
        benchmark_of("benchmark_nonlinear_solvers", "law")
    conda:
        STUDY_ENV
    resources:
        **resources_of("benchmark", runtime=60),
    shell:
        "OMP_NUM_THREADS={threads} python benchmarks/nonlinear_solvers.py --law {wildcards.law} --out {output} "
        "> {log} 2>&1"

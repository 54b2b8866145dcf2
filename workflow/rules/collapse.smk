# Meshing and simulation of each scenario of config["scenarios"].


rule mesh_column:
    """Initial mesh of the scenario's column (gmsh, size field of Section 3)."""
    output:
        mesh="results/{scenario}/initial_mesh.msh",
    params:
        scenario=scenario_json,
    log:
        log_of("mesh_column", "scenario"),
    benchmark:
        benchmark_of("mesh_column", "scenario")
    conda:
        STUDY_ENV
    resources:
        **resources_of("small"),
    shell:
        "python workflow/scripts/mesh_column.py --scenario-json {params.scenario:q} --out {output.mesh} > {log} 2>&1"


rule simulate_collapse:
    """Release to rest (or t_max): ALG2 at every backward-Euler step on the moving, remeshed domain."""
    input:
        mesh="results/{scenario}/initial_mesh.msh",
    output:
        nc="results/{scenario}/collapse.nc",
    params:
        scenario=scenario_json,
        checkpoint="results/{scenario}/checkpoint.npz",
        checkpoint_every=CHECKPOINT_EVERY,
    log:
        log_of("simulate_collapse", "scenario"),
    benchmark:
        benchmark_of("simulate_collapse", "scenario")
    conda:
        STUDY_ENV
    resources:
        **resources_of("simulation", runtime=180),
    shell:
        "OMP_NUM_THREADS={threads} python workflow/scripts/simulate_collapse.py --scenario-json {params.scenario:q} "
        "--mesh {input.mesh} --checkpoint {params.checkpoint} "
        "--checkpoint-every {params.checkpoint_every} --out {output.nc} > {log} 2>&1"


rule simulate_paper_scheme:
    """A paper scenario with the paper's own numerical scheme (study/paper_scheme.py; a failure is archived)."""
    output:
        nc="results/paper_scheme/{scheme_run}/collapse.nc",
    params:
        scenario=run_scenario(SCHEME_RUNS, "scheme_run"),
        checkpoint="results/paper_scheme/{scheme_run}/checkpoint.npz",
        checkpoint_every=CHECKPOINT_EVERY,
    log:
        log_of("simulate_paper_scheme", "scheme_run"),
    benchmark:
        benchmark_of("simulate_paper_scheme", "scheme_run")
    conda:
        STUDY_ENV
    resources:
        **resources_of("simulation", runtime=240),
    shell:
        SIMULATE_RUN

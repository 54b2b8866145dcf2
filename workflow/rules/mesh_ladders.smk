# Mesh ladders (study/mesh_ladders.py): one run per distinct setting of the sweeps of config["mesh_ladders"],
# then the convergence table (observed orders, Richardson estimates, the change each setting makes), the figure
# and the report section.


rule simulate_ladder_run:
    """One run of the mesh ladders (meshed in the run; same solver as simulate_collapse)."""
    output:
        nc="results/mesh_ladders/{ladder_run}/collapse.nc",
    params:
        scenario=run_scenario(LADDER_RUNS, "ladder_run"),
        checkpoint="results/mesh_ladders/{ladder_run}/checkpoint.npz",
        checkpoint_every=CHECKPOINT_EVERY,
    log:
        log_of("simulate_ladder_run", "ladder_run"),
    benchmark:
        benchmark_of("simulate_ladder_run", "ladder_run")
    conda:
        STUDY_ENV
    resources:
        # the finest levels: 1.65 mm and 0.5 ms steps to rest took 50-60 min here; slower laws may take hours
        **resources_of("simulation", runtime=600),
    shell:
        SIMULATE_RUN


rule mesh_ladders:
    """Which quantities of the deposit converge on each ladder (orders, Richardson), and the causes; report section."""
    input:
        nc=expand("results/mesh_ladders/{ladder_run}/collapse.nc", ladder_run=LADDER_RUNS),
    output:
        csv="results/mesh_ladders/table.csv",
        nc="results/mesh_ladders/table.nc",
        png=report_figure("paper_figures/mesh_ladders.png", "Convergence"),
        section="results/mesh_ladders/section.md",
    params:
        caption=STUDY_FIGURES["mesh_ladders"],
        section=json.dumps(config.get("mesh_ladders", {}), sort_keys=True),
        dpi=DPI,
    log:
        log_of("mesh_ladders"),
    benchmark:
        benchmark_of("mesh_ladders")
    conda:
        STUDY_ENV
    resources:
        **resources_of("figures"),
    shell:
        "python workflow/scripts/mesh_ladders.py --section-json {params.section:q} --csv {output.csv} "
        "--nc {output.nc} --figure {output.png} --section {output.section} --dpi {params.dpi} {input.nc} > {log} 2>&1"


rule mesh_ladder_maps:
    """Where the flow dissipates on each ladder level, at the ladders' first stored time (the bands)."""
    input:
        nc=expand("results/mesh_ladders/{ladder_run}/collapse.nc", ladder_run=LADDER_RUNS),
    output:
        png=report_figure("paper_figures/mesh_ladder_maps.png", "Convergence"),
    params:
        caption=STUDY_FIGURES["mesh_ladder_maps"],
        section=json.dumps(config.get("mesh_ladders", {}), sort_keys=True),
        dpi=DPI,
    log:
        log_of("mesh_ladder_maps"),
    benchmark:
        benchmark_of("mesh_ladder_maps")
    conda:
        STUDY_ENV
    resources:
        **resources_of("figures"),
    shell:
        "python workflow/scripts/mesh_ladder_maps.py --section-json {params.section:q} --figure {output.png} "
        "--dpi {params.dpi} {input.nc} > {log} 2>&1"

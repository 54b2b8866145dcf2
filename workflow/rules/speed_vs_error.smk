# Speed against error (study/speed_vs_error.py): one run per distinct setting of the sweeps of
# config["speed_vs_error"], then the error table, the figure and the report section.


rule simulate_sweep_run:
    """One run of the speed-against-error sweep (meshed in the run; same solver as simulate_collapse)."""
    output:
        nc="results/speed_vs_error/{run}/collapse.nc",
    params:
        scenario=run_scenario(SWEEP_RUNS, "run"),
        checkpoint="results/speed_vs_error/{run}/checkpoint.npz",
        checkpoint_every=CHECKPOINT_EVERY,
    log:
        log_of("simulate_sweep_run", "run"),
    benchmark:
        benchmark_of("simulate_sweep_run", "run")
    conda:
        STUDY_ENV
    resources:
        **resources_of("simulation"),
    shell:
        SIMULATE_RUN


rule speed_vs_error:
    """Error of r_f, h_f, t_f and h(x) against wall time for every run of the sweep; Pareto front; report section."""
    input:
        nc=expand("results/speed_vs_error/{run}/collapse.nc", run=SWEEP_RUNS),
        ladders=expand("results/mesh_ladders/{ladder_run}/collapse.nc", ladder_run=SWEEP_LADDER_RUNS),
    output:
        csv="results/speed_vs_error/table.csv",
        nc="results/speed_vs_error/table.nc",
        png=report_figure("paper_figures/speed_vs_error.png", "Speed against error"),
        section="results/speed_vs_error/section.md",
    params:
        caption=STUDY_FIGURES["speed_vs_error"],
        section=json.dumps(config.get("speed_vs_error", {}), sort_keys=True),
        ladders=" ".join(
            ([f"--ladder-section-json {shlex.quote(json.dumps(SWEEP_LADDERS, sort_keys=True))}"] if SWEEP_LADDERS else [])
            + [f"--ladder-result results/mesh_ladders/{name}/collapse.nc" for name in SWEEP_LADDER_RUNS]),
        dpi=DPI,
    log:
        log_of("speed_vs_error"),
    benchmark:
        benchmark_of("speed_vs_error")
    conda:
        STUDY_ENV
    resources:
        **resources_of("figures"),
    shell:
        "python workflow/scripts/speed_vs_error.py --section-json {params.section:q} --csv {output.csv} "
        "--nc {output.nc} --figure {output.png} --section {output.section} --dpi {params.dpi} {params.ladders} "
        "{input.nc} > {log} 2>&1"

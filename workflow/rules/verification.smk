rule verification_layers:
    """Uniform layers (Drucker–Prager, mu(I), Bingham) against their exact profiles."""
    output:
        csv="results/verification/layers.csv",
        png=report_figure("paper_figures/verification_layers.png", "Verification"),
    params:
        caption=STUDY_FIGURES["verification_layers"],
        ny=config["verification"]["ny"],
        increment_tol=config["verification"]["increment_tol"],
    log:
        log_of("verification_layers"),
    benchmark:
        benchmark_of("verification_layers")
    conda:
        STUDY_ENV
    resources:
        **resources_of("small", runtime=15),
    shell:
        "OMP_NUM_THREADS={threads} python workflow/scripts/verification_layers.py "
        "--ny {params.ny} --increment-tol {params.increment_tol} --csv {output.csv} --png {output.png} > {log} 2>&1"

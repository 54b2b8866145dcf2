rule verification_layers:
    """Uniform layers (Drucker–Prager, mu(I), Bingham) against their exact profiles."""
    output:
        csv="results/verification/layers.csv",
        png="paper_figures/verification_layers.png",
    params:
        ny=config["verification"]["ny"],
        increment_tol=config["verification"]["increment_tol"],
    log:
        "logs/verification_layers.log",
    benchmark:
        "logs/verification_layers.tsv"
    conda:
        "../envs/study.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    shell:
        "OMP_NUM_THREADS={threads} python workflow/scripts/verification_layers.py "
        "--ny {params.ny} --increment-tol {params.increment_tol} --csv {output.csv} --png {output.png} > {log} 2>&1"

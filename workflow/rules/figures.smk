# Figures and the report, drawn from the archived NetCDF results only
# (restyling never reruns a simulation). The figures and their runs: study/figures.py.
rule paper_figure:
    """One figure of the paper (study/figures.py) with our results."""
    input:
        unpack(figure_runs),
    output:
        png=report_figure("paper_figures/{figure}.png", "Paper figures"),
    wildcard_constraints:
        figure="fig[0-9]{2}_[a-z0-9_]+",
    params:
        caption=lambda wildcards: BY_NAME[wildcards.figure].title,  # drawn as its title
        runs=lambda wildcards, input: " ".join(f"--run {role}={path}" for role, path in input.items()),
        dpi=DPI,
    log:
        log_of("paper_figure", "figure"),
    benchmark:
        benchmark_of("paper_figure", "figure")
    conda:
        STUDY_ENV
    resources:
        **resources_of("figures"),
    shell:
        "python workflow/scripts/paper_figure.py --figure {wildcards.figure} {params.runs} --dpi {params.dpi} "
        "--out {output.png} > {log} 2>&1"


rule deposits_figure:
    """Final deposits h(x) of every scenario, one panel per slope, with r_f and h_f marked."""
    input:
        nc=expand("results/{scenario}/collapse.nc", scenario=SCENARIOS),
    output:
        png=report_figure("paper_figures/deposits.png", "Paper figures"),
    params:
        caption=STUDY_FIGURES["deposits"],
        dpi=DPI,
    log:
        log_of("deposits_figure"),
    benchmark:
        benchmark_of("deposits_figure")
    conda:
        STUDY_ENV
    resources:
        **resources_of("small"),
    shell:
        "python workflow/scripts/deposits_figure.py --dpi {params.dpi} --out {output.png} {input.nc} > {log} 2>&1"


rule reproduction_report:
    """paper_figures/REPORT.md: every claim of the paper with our value and a verdict; the figures embedded."""
    input:
        nc=expand("results/{scenario}/collapse.nc", scenario=SCENARIOS),
        figures=expand("paper_figures/{figure}.png", figure=PAPER_FIGURES),
        deposits="paper_figures/deposits.png",
        sections=(["results/speed_vs_error/section.md"] if SWEEP_RUNS else [])
        + (["results/mesh_ladders/section.md"] if LADDER_RUNS else [])
        + ([] if PAPER_ONLY else ["results/well_posedness/section.md"])
        + (["results/hard_cases/section.md"] if HARD_RUNS else [])
        + (["results/validation/section.md"] if VALIDATION_RUNS else [])
        + (["results/peer_deposits/section.md"] if PEER_RUNS else []),
        scheme=expand("results/paper_scheme/{scheme_run}/collapse.nc", scheme_run=SCHEME_RUNS),
        peers=["results/peer_deposits/table.csv"] if PEER_RUNS else [],
        ladders=["results/mesh_ladders/table.csv"] if LADDER_RUNS else [],
    output:
        report="paper_figures/REPORT.md",
    params:
        sections=lambda wildcards, input: " ".join(f"--section {path}" for path in input.sections),
        evidence=lambda wildcards, input: " ".join([f"--paper-scheme {path}" for path in input.scheme]
                                                   + [f"--peer-table {path}" for path in input.peers]
                                                   + [f"--ladder-table {path}" for path in input.ladders]),
    log:
        log_of("reproduction_report"),
    benchmark:
        benchmark_of("reproduction_report")
    conda:
        STUDY_ENV
    resources:
        **resources_of("figures"),
    shell:
        "python workflow/scripts/report.py --figures paper_figures --out {output.report} "
        "{params.sections} {params.evidence} {input.nc} > {log} 2>&1"

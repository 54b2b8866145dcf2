# Two entry points for a newcomer on Debian 12 (as root); each runs the set-up it needs.
PY := .venv/bin/python
export OMP_NUM_THREADS := 1
export OPENBLAS_NUM_THREADS := 1
export MKL_NUM_THREADS := 1

.PHONY: setup test figures paper report benchmark lint docs

setup:
	bash tools/setup.sh

## test: the whole test suite (unit, verification, pipeline smoke)
test: setup
	$(PY) -m pytest -ra

## figures: regenerate every figure with the Snakemake pipeline
figures: setup
	.venv/bin/snakemake -j2

## paper: the paper's scenarios, Figures 1-21 and the report only (no sweep, hard cases or validation)
paper: setup
	.venv/bin/snakemake -j2 --config paper_only=True

## report: Snakemake's report of the study, paper_figures/report.html (every figure with its caption, the config,
## the code version); runs what the figures still need first
report: figures
	.venv/bin/snakemake --report paper_figures/report.html

## benchmark: timings of the solver core (not a test)
benchmark: setup
	.venv/bin/snakemake -j2 --forcerun benchmark_alg_core benchmark_collapse_paper -- results/benchmarks/alg_core.csv results/benchmarks/collapse_paper_constant.json

## docs: the documentation (docs/, with the API reference) into docs/_build/html; warnings are errors
docs: setup
	$(PY) -m sphinx -E -W -n --keep-going -b html docs docs/_build/html

lint: setup
	.venv/bin/snakemake --lint

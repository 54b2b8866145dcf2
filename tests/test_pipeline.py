"""Pipeline smoke test: the quick config through every rule, outputs read back."""
import os
import shutil
import subprocess
import sys

import pandas as pd
import pytest

pytestmark = pytest.mark.pipeline

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    work = tmp_path_factory.mktemp("pipeline")
    for item in ("Snakefile", "workflow", "config", "benchmarks"):
        src = os.path.join(ROOT, item)
        (shutil.copytree if os.path.isdir(src) else shutil.copy)(src, work / item)
    snakemake = os.path.join(os.path.dirname(sys.executable), "snakemake")
    targets = ["all", "results/benchmarks/alg_core.csv"]
    run = subprocess.run([snakemake, *targets, "-j2", "--configfile", "config/quick.yaml"],
                         cwd=work, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ROOT})
    assert run.returncode == 0, run.stderr[-3000:]
    return work


def test_verification_layers_table(workdir):
    table = pd.read_csv(workdir / "results/verification/layers.csv")
    assert list(table["case"]) == ["drucker_prager", "bagnold", "bingham"]
    # coarse quick mesh (ny = 8): P2 is exact for the quadratic DP profile,
    # and within 1 % for the Bagnold and Bingham profiles
    errors = dict(zip(table["case"], table["max_relative_error"]))
    assert errors["drucker_prager"] < 1e-5
    assert errors["bagnold"] < 0.01 and errors["bingham"] < 0.01


def test_figure_is_a_real_png(workdir):
    png = workdir / "paper_figures/verification_layers.png"
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_benchmark_table_and_benchmark_files(workdir):
    with open(workdir / "results/benchmarks/alg_core.csv") as fh:
        header = fh.readline()
    assert "factorisation_s=" in header and "back_substitution_s=" in header
    table = pd.read_csv(workdir / "results/benchmarks/alg_core.csv", comment="#")
    assert table.loc[table["r"] == 1.0, "converged"].item()
    assert (workdir / "results/benchmarks/verification_layers.tsv").exists()


def test_bad_config_stops_before_any_job(tmp_path, workdir):
    bad = tmp_path / "bad.yaml"
    bad.write_text("verification: {ny: 1, tol: 1.0e-6}\nbenchmark: {nx: 4, ny: 8}\n")
    snakemake = os.path.join(os.path.dirname(sys.executable), "snakemake")
    run = subprocess.run([snakemake, "-n", "--configfile", str(bad)], cwd=workdir,
                         capture_output=True, text=True)
    message = run.stdout + run.stderr
    assert run.returncode != 0
    assert "['verification']['ny']" in message and "is less than the minimum of 2" in message

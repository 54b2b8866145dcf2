"""Pipeline smoke test: the quick config through every rule kind, outputs read back and checked."""
import json
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

from study import error_bars
from study.claims import CLAIMS, MASS_CLAIM
from solver.fields import METRICS, NODE_FIELDS
from study.figures import FIGURES, STUDY_FIGURES

pytestmark = pytest.mark.pipeline

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SNAKEMAKE = os.path.join(os.path.dirname(sys.executable), "snakemake")
ENV = {**os.environ, "PYTHONPATH": ROOT}
QUICK = ["--configfile", "config/quick.yaml"]

# Pinned quick-config results (1.5-3 cm mesh, dt 1 ms, t = 0.2 s; measured 2026-12-15 with the collapse's
# numerics of that day: steps solved to their optimality residuals with the local r, the spectral r_f and
# Nesterov's restarted extrapolation, 12 iterations per step; with the paper's increments and 60 iterations
# per step (Gauss points, r_f = r / h_b): 0.1081/0.1400, 0.0967/0.1400, 0.1509/0.1114, 0.1061/0.1400; with
# the paper's vertices, 2026-12-13: 0.1169/0.1407, 0.1017/0.1399, 0.1513/0.1096, 0.1055/0.1398).
# Tolerances allow for round-off differences between machines, not for changed physics.
# With the landing of the front's overhangs and the area-keeping remesh (2026-12-15, later): 126-177
# vertices landed per run; before it 0.1064/0.1400, 0.0968/0.1400, 0.1509/0.1113, 0.1064/0.1400.
EXPECTED = {  # scenario: (x_f - r0 at 0.2 s in m, thickness at the wall in m)
    "mu_i_theta0": (0.1104, 0.1400),
    "eta1_theta0": (0.0970, 0.1400),
    "eta1_theta16_nogate": (0.1520, 0.1117),
    "eta1_theta0_nogate_adherence": (0.1062, 0.1400),
}
STEPS = 200


def snakemake(workdir, *args):
    return subprocess.run([SNAKEMAKE, *args], cwd=workdir, capture_output=True, text=True, env=ENV)


def job_counts(output):
    """``{rule: count}`` from the job-stats table of a Snakemake run or dry run."""
    table = output.split("Job stats:")[1] if "Job stats:" in output else ""
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)
            if m.group(1) != "total"}


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    work = tmp_path_factory.mktemp("pipeline")
    for item in ("Snakefile", "workflow", "config", "benchmarks"):
        src = os.path.join(ROOT, item)
        (shutil.copytree if os.path.isdir(src) else shutil.copy)(src, work / item)
    run = snakemake(work, "all", "results/benchmarks/alg_core.csv", "-j2", *QUICK)
    assert run.returncode == 0, run.stderr[-3000:]
    counts = job_counts(run.stdout + run.stderr)
    assert counts["mesh_column"] == counts["simulate_collapse"] == len(quick_scenarios()["scenarios"]), counts
    return work


def quick_scenarios():
    with open(os.path.join(ROOT, "config", "quick.yaml")) as fh:
        return yaml.safe_load(fh)


def test_every_rule_left_its_log_and_benchmark(workdir):
    for name in quick_scenarios()["scenarios"]:
        for rule in ("mesh_column", "simulate_collapse"):
            assert (workdir / f"logs/{rule}/{name}.log").exists()
            table = pd.read_csv(workdir / f"logs/{rule}/{name}.tsv", sep="\t")
            assert table["s"].iloc[0] > 0
    rules = ["metrics_table", "deposits_figure", "verification_layers", "benchmark_alg_core", "reproduction_report"]
    rules += [f"paper_figure/{figure.name}" for figure in FIGURES]
    for rule in rules:
        assert (workdir / f"logs/{rule}.log").exists(), rule
        assert (workdir / f"logs/{rule}.tsv").exists(), rule


def test_each_scenario_archived_as_cf_ugrid_netcdf(workdir):
    config = quick_scenarios()
    for name, entries in config["scenarios"].items():
        path = workdir / f"results/{name}/collapse.nc"
        with xr.open_dataset(path) as ds:
            assert ds.attrs["Conventions"] == "CF-1.11 UGRID-1.0"
            assert ds.attrs["scenario_name"] == name
            stored = yaml.safe_load(ds.attrs["scenario"])
            for key, value in {**config["defaults"], **entries}.items():
                assert stored[key] == value, (name, key)
            assert ds["time"].attrs["units"] == "s" and ds.sizes["time"] == STEPS
            # snapshots at 0.06, 0.12 and 0.18 s and the final state, each with its own mesh
            assert list(ds["snapshot_time"].values.round(6)) == [0.06, 0.12, 0.18, 0.2]
            # the final state has its solved fields (not those of a fresh mesh after a remesh)
            assert ds["mesh3_strain_rate_norm"].values.max() > 1.0
            for k in range(4):
                assert ds[f"mesh{k}"].attrs["cf_role"] == "mesh_topology"
                for field, spec in NODE_FIELDS.items():
                    assert ds[f"mesh{k}_{field}"].attrs["units"] == spec.units
            assert ds["surface_height"].dims == ("snapshot", "x")
            assert ds["surface_height"].attrs["units"] == "m"
            for metric, spec in METRICS.items():
                assert ds[metric].attrs["units"] == spec.units


def test_metrics_table_matches_pinned_values(workdir):
    table = pd.read_csv(workdir / "results/metrics.csv").set_index("scenario")
    assert set(table.index) == set(quick_scenarios()["scenarios"])
    assert {"runout", "final_height", "front_stop_time", "mass_drift", "steps", "total_iterations",
            "wall_time"} <= set(table.columns)
    for name, (runout, height) in EXPECTED.items():
        row = table.loc[name]
        assert row["runout"] == pytest.approx(runout, rel=0.02), name
        assert row["final_height"] == pytest.approx(height, rel=0.01), name
        assert abs(row["mass_drift"]) < 1e-4, name       # measured at most 3e-6 (landings and remeshes keep the area)
        assert row["steps"] == STEPS and row["stop_reason"].startswith("t_max")
        # iterations are an output of the residual stopping rule (measured 11.6-12.1 per step)
        assert 2 * STEPS <= row["total_iterations"] <= 100 * STEPS
    with xr.open_dataset(workdir / "results/metrics.nc") as ds:
        assert ds.attrs["Conventions"] == "CF-1.11"
        assert ds["runout"].attrs["units"] == "m"
        for name in EXPECTED:
            assert float(ds["runout"].sel(scenario=name)) == pytest.approx(table.loc[name, "runout"], rel=1e-5)


def png_ok(path):
    data = path.read_bytes()
    # at the quick config's 60 dpi and print size (a one-panel figure 90 mm wide) the set-up figure
    # is 18.9 kB; the test below of its grey levels is the check that it is not blank
    return data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_every_paper_figure_is_a_real_png(workdir):
    from PIL import Image
    names = [f.name for f in FIGURES] + ["deposits", "verification_layers"]
    assert len(FIGURES) == 21
    for name in names:
        path = workdir / f"paper_figures/{name}.png"
        assert png_ok(path), name
        with Image.open(path) as image:
            pixels = np.asarray(image.convert("L"))
        # not a blank canvas: a spread of grey levels
        assert pixels.std() > 10 and len(np.unique(pixels)) > 50, name


def test_report_gives_every_claim_a_verdict(workdir):
    text = (workdir / "paper_figures/REPORT.md").read_text()
    rows = [line for line in text.splitlines() if re.match(r"^\| \d+ \|", line)]
    assert len(rows) == len(CLAIMS) + 1
    # the cells of each row (a pipe in a cell is escaped); the verdict is the 7th, the paper's scheme the 8th
    verdicts = [re.split(r"(?<!\\)\|", row)[6].strip() for row in rows]
    for claim, row, verdict in zip(CLAIMS + [MASS_CLAIM], rows, verdicts):
        assert claim.statement.replace("|", "\\|") in row
        assert verdict in ("PASS", "**FAIL**"), row         # the quick config has every scenario a claim needs
    passed = verdicts.count("PASS")
    assert f"**{passed} of {len(rows)} claims pass" in text
    failed = verdicts.count("**FAIL**")      # each failure has its line of why
    assert len(re.findall(r"^- claim \d+ \(`\w+`\): \S", text, re.M)) == failed
    for figure in FIGURES:
        assert f"]({figure.name}.png)" in text


def test_speed_against_error_table_figure_and_report_section(workdir):
    """One row per (run, sweep membership); the case has a mesh ladder of its name, so its errors are against
    the ladder's limit, with the limit's own error; r_f's error against the sweep's finest level is zero there;
    every error is finite; in the report."""
    sweep = quick_scenarios()["speed_vs_error"]
    table = pd.read_csv(workdir / "results/speed_vs_error/table.csv")
    assert len(table) == sum(len(levels) for levels in sweep["sweeps"].values())
    assert table["run"].nunique() == 7                      # the base level is shared by three sweeps
    finest = table[(table["sweep"] == "mesh") & (table["h_min"] == sweep["sweeps"]["mesh"][-1]["h_min"])]
    assert len(finest) == 1 and (finest["runout_error"] == 0).all() and not table["reference"].any()
    assert table["quantity"].nunique() == 1 and table["quantity"].iloc[0] in error_bars.ERROR_QUANTITIES
    assert np.isfinite(table["error"]).all() and (table["error"] >= 0).all()
    assert np.isfinite(table["reference_error"]).all() and (table["reference_error"] >= 0).all()
    assert not table["failed"].any()
    for column in ("runout_error", "final_height_error", "stop_time_error", "profile_error", "cost_floor_ratio"):
        assert np.isfinite(table[column]).all() and (table[column] >= 0).all(), column
    assert (table["cost_floor_ratio"] > 1).all()            # never cheaper than one linear solve per step
    dataset = xr.open_dataset(workdir / "results/speed_vs_error/table.nc")
    assert dataset["runout_error"].attrs["long_name"].startswith("relative error of the runout")
    assert png_ok(workdir / "paper_figures/speed_vs_error.png")
    text = (workdir / "paper_figures/REPORT.md").read_text()
    assert "## Speed against error" in text and "](speed_vs_error.png)" in text
    assert re.search(r"Errors of \S+ against the (Richardson limit|finest level) of its mesh ladder", text)
    assert "within 1 % of the ladder's reference: " in text
    assert "| tolerance | residual tolerance residual_tol | 0.1 / 0.01 / 0.001 |" in text     # its observed order


def test_mesh_ladders_table_figure_and_report_section(workdir):
    """The quick ladder (three levels, h_min and dt halved) and its one changed setting: a row per membership,
    every quantity finite, a deposit difference from the second level on, orders in the report's table."""
    section = quick_scenarios()["mesh_ladders"]
    table = pd.read_csv(workdir / "results/mesh_ladders/table.csv")
    assert len(table) == sum(len(levels) for levels in section["sweeps"].values()) and table["run"].nunique() == 4
    assert not table["failed"].any()
    for column in ("runout", "runout_h1mm", "runout_h2mm", "runout_h5mm", "final_height"):
        assert np.isfinite(table[column]).all() and (table[column] > 0).all(), column
    ladder = table[table["ladder"]].sort_values("level")
    assert ladder["deposit_difference"].isna().tolist() == [True, False, False]
    assert (ladder["deposit_difference"].iloc[1:] > 0).all()
    dataset = xr.open_dataset(workdir / "results/mesh_ladders/table.nc")
    assert dataset["runout_h2mm"].attrs["units"] == "m"
    assert png_ok(workdir / "paper_figures/mesh_ladders.png")
    assert png_ok(workdir / "paper_figures/mesh_ladder_maps.png")      # the runs stored their state at 0.05 s
    # the energy budget of every run: its shares of gravity's work add up to it, to the unbalanced forces
    shares = table[[c for c in table.columns if c.startswith("share_")]]
    assert (table["gravity_work"] > 0).all() and shares.shape[1] == 8
    assert np.allclose(shares.sum(axis=1) - 2 * shares["share_mesh_change"], 1.0, atol=1e-9)
    assert (shares["share_unbalanced"].abs() < 0.01).all()
    text = (workdir / "paper_figures/REPORT.md").read_text()
    assert "## Mesh ladders: which quantities converge" in text and "](mesh_ladders.png)" in text
    assert "Where gravity's work went, to the end of each level's run" in text
    assert re.search(r"^\| r\(h>2mm\) \| [0-9.]+ / [0-9.]+ / [0-9.]+ \| ", text, re.M)
    assert "| half_step | 16 mm |" in text
    # the metrics table's error bars: the quick scenario eta1_theta0 (h_min 15 mm) has no ladder level of its h_min
    assert "| r_f mesh error (method) |" in text
    assert re.search(r"^\| eta1_theta0 \| .* \| no ladder level at its h_min, or a failed level \|", text, re.M)


def test_well_posedness_table_figure_and_report_section(workdir):
    """Every quick scenario at its stored flowing states; shares are fractions; the ill-posed share of the
    flowing area falls as the viscosity rises (eta = 0.1, 1, 10 Pa s at 0 deg: the Drucker-Prager fluid is
    ill-posed where ||D|| < 0.0157 p / eta, docs/well_posedness.md)."""
    table = pd.read_csv(workdir / "results/well_posedness/table.csv")
    assert set(table["scenario"]) == set(quick_scenarios()["scenarios"])
    for column in ("ill_posed_fraction", "ill_posed_energy", "flowing_fraction", "floored_fraction"):
        assert ((table[column] >= 0) & (table[column] <= 1)).all(), column
    share = table.groupby("scenario")["ill_posed_fraction"].mean()
    assert share["eta0p1_theta0"] > share["eta1_theta0"] > share["eta10_theta0"], share.to_dict()
    assert png_ok(workdir / "paper_figures/well_posedness.png")
    text = (workdir / "paper_figures/REPORT.md").read_text()
    # the three snapshots and the state at t_max
    assert "## Where the runs are ill-posed" in text and "| `eta0p1_theta0` | 4 |" in text


def test_hard_cases_table_figure_and_report_section(workdir):
    """Each quick hard case on two meshes: checks pass, the change under refinement is given, in the report."""
    cases = quick_scenarios()["hard_cases"]["cases"]
    levels = {case: 1 if "h_min" in entries else 2 for case, entries in cases.items()}   # own mesh: one run
    table = pd.read_csv(workdir / "results/hard_cases/table.csv")
    assert list(table["case"]) == [case for case, n in levels.items() for _ in range(n)]
    assert list(table["level"]) == [level for n in levels.values() for level in range(n)]
    assert table["passed"].all() and table["completed"].all() and table["finite"].all()
    assert (table["max_mass_deviation"].abs() < 0.008).all() and (table["energy_excess"] <= 0.01).all()
    refined = table[table["level"] == 1]
    assert np.isfinite(refined["runout_change"]).all() and table[table["level"] == 0]["runout_change"].isna().all()
    assert png_ok(workdir / "paper_figures/hard_cases.png")
    text = (workdir / "paper_figures/REPORT.md").read_text()
    assert "## Hard cases (numerical stability)" in text and f"**{len(table)} of {len(table)} runs pass" in text


def test_peer_deposits_table_and_section(workdir):
    """The quick config's coarse peer comparison (two laws against Basilisk's two levels): measures for every
    source, the peer's runouts of its README (A: mu(I) 0.231 / 0.274 m, eta = 1 0.192 / 0.217 m), ratios to mu(I)
    zero for mu(I) itself, and the report's section with the claims the peer speaks to."""
    table = pd.read_csv(workdir / "results/peer_deposits/table.csv")
    assert sorted(set(table["source"])) == ["level 7", "level 8", "ours"] and len(table) == 6
    peer = table[table["source"] != "ours"].set_index(["law", "source"])["runout_a"]
    assert peer[("mui", "level 7")] == pytest.approx(0.231, abs=6e-4) and peer[("eta1", "level 8")] == pytest.approx(
        0.217, abs=6e-4)
    assert (table[table["law"] == "mui"]["runout_a_ratio"] == 0.0).all()
    ours = table[table["source"] == "ours"]
    assert np.isfinite(ours["runout_a"]).all() and (ours["runout_a"] > 0).all() and (ours["wall_time"] > 0).all()
    assert png_ok(workdir / "paper_figures/peer_deposits.png")
    text = (workdir / "paper_figures/REPORT.md").read_text()
    assert "## Final deposits against an independent code" in text and "| `eta1_runout` |" in text


def test_the_report_has_the_papers_scheme_column_and_classifies_the_failing_claims(workdir):
    """The quick config's three paper-scheme runs (coarse): the claims table's column, a value in it for the
    claims those runs serve, and a class for every failing claim."""
    text = (workdir / "paper_figures/REPORT.md").read_text()
    assert "| the paper's scheme (verdict) |" in text
    claims = [line for line in text.splitlines() if line.startswith("| ") and line.count(" | ") >= 6]
    eta1 = next(line for line in claims if "eta = 1 Pa s: the final runout is 5 % smaller" in line)
    assert "[paper_scheme_eta1_theta0, paper_scheme_mu_i_theta0])" in eta1 or "paper_scheme_" in eta1
    failing = [line for line in text.splitlines() if line.startswith("- claim ")]
    assert failing and all("**Class: " in line for line in failing)
    assert "Left out of this report" not in text                # the scheme, the peer table and the ladders given


def test_verification_layers_table(workdir):
    table = pd.read_csv(workdir / "results/verification/layers.csv")
    assert list(table["case"]) == ["drucker_prager", "bagnold", "bingham"]
    # coarse quick mesh (ny = 8): P2 is exact for the quadratic DP profile,
    # and within 1 % for the Bagnold and Bingham profiles
    errors = dict(zip(table["case"], table["max_relative_error"]))
    assert errors["drucker_prager"] < 1e-5
    assert errors["bagnold"] < 0.01 and errors["bingham"] < 0.01


def test_benchmark_table(workdir):
    with open(workdir / "results/benchmarks/alg_core.csv") as fh:
        header = fh.readline()
    assert "factorisation_s=" in header and "back_substitution_s=" in header
    table = pd.read_csv(workdir / "results/benchmarks/alg_core.csv", comment="#")
    assert table.loc[table["r"] == 1.0, "converged"].item()


def test_restyling_a_figure_reruns_no_simulation(workdir):
    dry = snakemake(workdir, "-n", *QUICK, "--forcerun", "deposits_figure")
    assert dry.returncode == 0, dry.stderr[-2000:]
    assert job_counts(dry.stdout + dry.stderr) == {"deposits_figure": 1, "reproduction_report": 1, "all": 1}


def test_a_new_scenario_is_one_config_entry(workdir, tmp_path):
    config = quick_scenarios()
    config["scenarios"]["eta0p5_theta0"] = {"law": "constant", "eta": 0.5}
    config["scenarios"]["mu_i_theta0"]["dt"] = 5e-4        # a changed entry reruns that scenario
    path = tmp_path / "more.yaml"
    path.write_text(yaml.safe_dump(config, sort_keys=False))   # the hard-case table follows the config's order
    dry = snakemake(workdir, "-n", "--configfile", str(path))
    assert dry.returncode == 0, dry.stderr[-2000:]
    counts = job_counts(dry.stdout + dry.stderr)
    assert counts.pop("paper_figure") >= 6        # the figures of theta = 0 with mu(I) or constant eta
    assert counts == {"mesh_column": 2, "simulate_collapse": 2, "metrics_table": 1, "deposits_figure": 1,
                      "well_posedness": 1, "reproduction_report": 1, "all": 1}


@pytest.mark.parametrize("change,words", [
    ({"dt": 0.0}, ["['scenarios']['eta1_theta0_nogate_adherence']['dt']", "less than or equal to the minimum of 0"]),
    ({"h_min": 0.02, "h_max": 0.01}, ["scenario 'eta1_theta0_nogate_adherence': h_max = 0.01", "must be >= h_min"]),
    ({"etta": 1.0}, ["['eta1_theta0_nogate_adherence']['etta'] = 1.0: unknown key (did you mean 'eta'?)"]),
    ({"k": float("nan")}, ["['eta1_theta0_nogate_adherence']['k'] = nan: must be a finite number"]),
    ({"t_max": 1e9}, ["['t_max'] = 1000000000.0: 1000000000.0 is greater than the maximum of 1000"]),
])
def test_bad_config_stops_before_any_job(workdir, tmp_path, change, words):
    config = quick_scenarios()
    config["scenarios"]["eta1_theta0_nogate_adherence"].update(change)
    config["scenarios"]["never_run"] = {}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    run = snakemake(workdir, "-j2", "--configfile", str(path))
    message = run.stdout + run.stderr
    assert run.returncode != 0
    for w in words:
        assert w in message
    assert "$defs" not in message and "additionalProperties" not in message    # no schema dump
    assert not (workdir / "results/never_run").exists()


def test_a_bad_scenario_name_stops_before_any_job(workdir, tmp_path):
    config = quick_scenarios()
    config["scenarios"]["never/run"] = {}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    run = snakemake(workdir, "-n", "--configfile", str(path))
    assert run.returncode != 0 and "['scenarios'] = 'never/run': 'never/run' does not match" in run.stdout + run.stderr


def test_exponent_numbers_in_the_config_are_the_same_numbers(workdir, tmp_path):
    """Snakemake's YAML 1.1 loader reads ``1e-3`` as a string; the Snakefile makes it the number (no job reruns)."""
    text = open(os.path.join(ROOT, "config", "quick.yaml")).read()
    assert "  dt: 0.001\n" in text and "  t_max: 0.2\n" in text
    path = tmp_path / "exponents.yaml"
    path.write_text(text.replace("  dt: 0.001\n", "  dt: 1e-3\n").replace("  t_max: 0.2\n", "  t_max: 2E-1\n"))
    dry = snakemake(workdir, "-n", "--configfile", str(path))
    assert dry.returncode == 0, dry.stderr[-2000:]
    assert job_counts(dry.stdout + dry.stderr) == {}


def report_data(text, script):
    """The data of one script of Snakemake's HTML report (``<script id="results"> var results = <JSON>;``)."""
    return json.loads(re.search(rf'<script id="{script}">\s*var \w+ = (.*);\s*</script>', text).group(1))


def test_snakemakes_report_holds_every_figure_drawn_with_its_caption(workdir, tmp_path):
    """`snakemake --report` (`make report`): one HTML file with every figure of the run embedded, each captioned
    from study/figures.py, and the description page with the code version and the config."""
    import html

    from solver.io.archive import code_version

    report = tmp_path / "report.html"
    run = snakemake(workdir, "--report", str(report), *QUICK)
    assert run.returncode == 0, run.stderr[-3000:]
    text = report.read_text()
    drawn = sorted(f"paper_figures/{path.name}" for path in (workdir / "paper_figures").glob("*.png"))
    assert len(drawn) == len(FIGURES) + len(STUDY_FIGURES)          # the quick config draws every figure
    results = report_data(text, "results")
    assert sorted(results) == drawn
    captions = {**{f"paper_figures/{f.name}.png": f.title for f in FIGURES},
                **{f"paper_figures/{name}.png": caption for name, caption in STUDY_FIGURES.items()}}
    for path, result in results.items():
        assert html.unescape(result["caption"]) == f"<p>{captions[path]}</p>", path
        assert re.match(r"data:image/png;.*base64,iVBOR", result["data_uri"]), path       # embedded, not linked
    assert {path for figures in report_data(text, "categories")["1. Paper figures"].values()
            for path in figures} == {f"paper_figures/{f.name}.png" for f in FIGURES} | {"paper_figures/deposits.png"}
    description = html.unescape(re.sub(r"<[^>]+>", "", report_data(text, "workflow-desc")))
    assert f"Code version\n{code_version()}: the git commit" in description
    assert '"figures": {\n    "dpi": 60\n  }' in description                  # the config it ran with


# Last in the file: it reruns one simulation, so later dry runs would see downstream jobs to redo.
def test_an_interrupted_job_is_rerun_and_resumes_from_its_checkpoint(workdir):
    """SIGKILL to Snakemake and its job midway; the next run reruns the job, which resumes, with the same result."""
    import signal
    import time

    scenario = "eta1_theta0"
    target = f"results/{scenario}/collapse.nc"
    names = ("runout", "final_height", "front_stop_time", "mass_drift", "steps", "total_iterations")
    with xr.open_dataset(workdir / target) as ds:
        before = {name: float(ds[name]) for name in names}
    checkpoint = workdir / f"results/{scenario}/checkpoint.npz"
    job = subprocess.Popen([SNAKEMAKE, "-j1", "--forcerun", "simulate_collapse", target, *QUICK], cwd=workdir,
                           env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 600
    while not checkpoint.exists() and time.time() < deadline and job.poll() is None:
        time.sleep(0.1)
    os.killpg(job.pid, signal.SIGKILL)
    job.wait(timeout=60)
    assert checkpoint.exists() and not (workdir / target).exists(), "the job must be killed midway"
    assert snakemake(workdir, "--unlock", *QUICK).returncode == 0
    dry = snakemake(workdir, "-n", target, *QUICK)
    assert job_counts(dry.stdout + dry.stderr) == {"simulate_collapse": 1}
    run = snakemake(workdir, "-j1", target, *QUICK)
    assert run.returncode == 0, run.stderr[-3000:]
    log = (workdir / f"logs/simulate_collapse/{scenario}.log").read_text()
    assert "resumed from" in log and "1 restarts" in log and not checkpoint.exists()
    with xr.open_dataset(workdir / target) as ds:
        assert {name: float(ds[name]) for name in names} == before

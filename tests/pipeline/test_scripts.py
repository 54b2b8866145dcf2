"""The workflow scripts refuse bad arguments and damaged result files, and overwrite nothing."""
import json
import os
import subprocess
import sys

import pytest

from solver.io.archive import write_result

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_script(script, *args):
    return subprocess.run([sys.executable, os.path.join(ROOT, "workflow", "scripts", script), *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)


BAD_CLI = [
    (["--scenario-json", "{not json"], "--scenario-json = '{not json': not valid JSON"),
    (["--scenario-json", "[1, 2]"], "--scenario-json = [1, 2]: must be a JSON mapping of scenario keys"),
    (["--scenario-json", '{"dt": 0}'], "--scenario-json: ['dt'] = 0: 0 is less than or equal to the minimum of 0"),
    (["--scenario-json", '{"t_max": 1e9}'], "['t_max'] = 1000000000.0: 1000000000.0 is greater than the maximum"),
    (["--scenario-json", '{"law": "constant", "k": NaN}'], "['k'] = nan: must be a finite number"),
    (["--scenario-json", '{"etta": 1}'], "['etta'] = 1: unknown key (did you mean 'eta'?)"),
    (["--scenario-json", '{"name": "../x"}'], "--scenario-json: name = '../x': '../x' does not match"),
    (["--scenario-json", '{"mu_2": 0.1}'], "mu_2 = 0.1: must be >= mu_s"),
    (["--scenario-json", "{}", "--mesh", "missing.msh"], "mesh file missing.msh does not exist"),
    (["--scenario-json", "{}", "--checkpoint-every", "-1"], "--checkpoint-every = -1.0: must be a number of seconds"),
]


@pytest.mark.verification
@pytest.mark.parametrize("args, words", BAD_CLI, ids=[w[:25] for _, w in BAD_CLI])
def test_the_simulation_script_rejects_bad_arguments_and_overwrites_nothing(tmp_path, args, words):
    out = tmp_path / "collapse.nc"
    out.write_text("an earlier result")
    done = run_script("simulate_collapse.py", *args, "--out", str(out))
    assert done.returncode == 2 and words in done.stderr, done.stderr[-2000:]
    assert out.read_text() == "an earlier result"


@pytest.mark.verification
@pytest.mark.parametrize("settings", ['{"dt": 0}', '{"k": Infinity}', '{"name": "a b"}'])
def test_the_mesh_script_refuses_what_a_config_would_and_writes_nothing(tmp_path, settings):
    done = run_script("mesh_column.py", "--scenario-json", settings, "--out", str(tmp_path / "mesh.msh"))
    assert done.returncode == 2 and done.stderr.startswith("error: --scenario-json"), done.stderr[-2000:]
    assert os.listdir(tmp_path) == []


@pytest.fixture(scope="module")
def damaged_results(coarse_run, tmp_path_factory):
    folder = tmp_path_factory.mktemp("damaged")
    good = str(folder / "good.nc")
    write_result(coarse_run, good)
    data = open(good, "rb").read()
    (folder / "truncated.nc").write_bytes(data[: len(data) // 3])
    (folder / "text.nc").write_text("not a NetCDF file\n")
    return folder


PLOTTING = [
    ("paper_figure.py", lambda nc, out: ["--figure", "fig06_mu_i_vs_eta1_theta0", "--run", f"reference={nc}",
                                          "--run", f"other={nc}", "--out", out]),
    ("deposits_figure.py", lambda nc, out: [nc, "--out", out]),
    ("metrics_table.py", lambda nc, out: ["--csv", out, "--nc", out + ".nc", nc]),
    ("report.py", lambda nc, out: ["--figures", os.path.dirname(out), "--out", out, nc]),
    ("hard_cases.py", lambda nc, out: ["--section-json", json.dumps(
        {"cases": {"a": {}}, "refined": {"h_min": 0.01}}), "--csv", out, "--nc", out + ".nc", "--figure",
        out + ".png", "--section", out + ".md", nc]),
]


@pytest.mark.verification
@pytest.mark.parametrize("damage", ["truncated.nc", "text.nc", "missing.nc"])
@pytest.mark.parametrize("script, arguments", PLOTTING, ids=[p[0] for p in PLOTTING])
def test_post_processing_scripts_reject_a_damaged_result_file(damaged_results, tmp_path, script, arguments, damage):
    nc = str(damaged_results / damage)
    out = str(tmp_path / "output")
    done = run_script(script, *arguments(nc, out))
    assert done.returncode == 2, done.stderr[-2000:]
    assert nc in done.stderr and ("not a readable NetCDF file" in done.stderr or "does not exist" in done.stderr)
    assert os.listdir(tmp_path) == []


@pytest.mark.verification
def test_scripts_given_good_inputs_write_their_outputs_and_no_temporary_file(damaged_results, tmp_path):
    """The output checks and the atomic writes leave the outputs, and only them (no probe, no .part file)."""
    good = str(damaged_results / "good.nc")
    figure = tmp_path / "figures" / "deposits.png"
    done = run_script("deposits_figure.py", good, "--out", str(figure))
    assert done.returncode == 0, done.stderr[-2000:]
    assert os.listdir(figure.parent) == ["deposits.png"] and figure.stat().st_size > 0
    mesh = tmp_path / "mesh" / "initial_mesh.msh"
    done = run_script("mesh_column.py", "--scenario-json", '{"name": "a", "h_min": 0.02, "h_max": 0.04}',
                      "--out", str(mesh))
    assert done.returncode == 0, done.stderr[-2000:]
    assert os.listdir(mesh.parent) == ["initial_mesh.msh"]
    assert open(mesh, "rb").read(len("$MeshFormat")) == b"$MeshFormat"

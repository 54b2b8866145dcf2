"""The pipeline under a real scheduler: a one-node SLURM cluster (tools/slurm-local.sh) and the SLURM profile.

Two quick scenarios (mesh_column, simulate_collapse with checkpoints, metrics_table) run once
locally and once through ``--profile workflow/profiles/slurm`` on the local partition; one
simulation is cancelled with ``scancel`` midway and must be retried and resume from its
checkpoint.  About 5 minutes (the executor plugin checks job states every 40 s or more);
needs root on Debian (apt installs munge, SLURM 22.05 and MariaDB for slurmdbd on the first
run).  ``SLURM_TEST=0`` skips it.
"""
import csv
import io
import os
import re
import shutil
import subprocess
import sys
import time

import pandas as pd
import pytest
import yaml

from declared_rules import declared_rules

pytestmark = [pytest.mark.pipeline, pytest.mark.slurm]

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SNAKEMAKE = os.path.join(os.path.dirname(sys.executable), "snakemake")
CLUSTER = os.path.join(ROOT, "tools", "slurm-local.sh")
STATE = "/tmp/slurm-local"
ENV = {**os.environ, "PYTHONPATH": ROOT, "USER": os.environ.get("USER", "root"),   # the plugin reads $USER
       "SLURM_CONF": os.path.join(STATE, "slurm.conf"), "SLURM_LOCAL_DIR": STATE}
SCENARIOS = ("eta1_theta0", "mu_i_theta0")
KILLED = "eta1_theta0"                     # its simulation is cancelled midway
KILLED_T_MAX = 0.6                         # s: its run to rest, about 600 steps of 1 ms
TARGETS = ["results/metrics.csv", "results/metrics.nc"]
RULES = ("mesh_column", "simulate_collapse", "metrics_table")
DAEMONS = ("munged", "mariadbd", "slurmdbd", "slurmctld", "slurmd")


def skip_reason():
    if os.environ.get("SLURM_TEST") == "0":
        return "SLURM_TEST=0"
    if os.geteuid() != 0:
        return "the one-node SLURM cluster needs root (tools/slurm-local.sh)"
    if not shutil.which("apt-get") and not shutil.which("slurmctld"):
        return "no apt-get to install SLURM (Debian 12 expected)"
    return None


if skip_reason():
    pytestmark.append(pytest.mark.skip(reason=skip_reason()))


def cluster(command):
    return subprocess.run(["bash", CLUSTER, command], capture_output=True, text=True, env=ENV, timeout=900)


def daemon_pids():
    pids = {}
    for name in DAEMONS:
        try:
            with open(os.path.join(STATE, f"{name}.pid")) as fh:
                pids[name] = int(fh.read())
        except (OSError, ValueError):
            pass
    return pids


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:         # a zombie has ended
        return fh.read().rsplit(")", 1)[1].split()[0] != "Z"


def sacct(*args):
    since = time.strftime("%Y-%m-%dT%H:%M", time.localtime(time.time() - 86400))
    out = subprocess.run(["sacct", "-X", "--parsable2", "--noheader", "--starttime", since, *args], capture_output=True, text=True,
                         env=ENV, check=True).stdout
    return list(csv.reader(io.StringIO(out), delimiter="|"))


def declared_resources(work):
    """``{rule: (threads, mem_mb, runtime)}`` as the workflow in ``work`` declares them (Snakemake's rule objects)."""
    rules = declared_rules(work)
    return {rule: (rules[rule]["threads"], rules[rule]["mem_mb"], rules[rule]["runtime"]) for rule in RULES}


def workdir(path):
    for item in ("Snakefile", "workflow", "config", "benchmarks"):
        src = os.path.join(ROOT, item)
        (shutil.copytree if os.path.isdir(src) else shutil.copy)(src, path / item)
    with open(os.path.join(ROOT, "config", "quick.yaml")) as fh:
        config = yaml.safe_load(fh)
    config["scenarios"] = {name: config["scenarios"][name] for name in SCENARIOS}
    # the cancelled run must outlive its first checkpoints: to 0.2 s it took 4 s on an idle machine and
    # had ended (a resume at its last step, 200) when the cancel came
    config["scenarios"][KILLED] = {**config["scenarios"][KILLED], "t_max": KILLED_T_MAX}
    # the parts that are not about these two scenarios (the paper's scheme names others of the quick config)
    for key in ("speed_vs_error", "mesh_ladders", "hard_cases", "paper_scheme"):
        config.pop(key)
    assert config["checkpoint_every"] == 1
    (path / "two.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def slurm_cluster():
    started = cluster("start")
    try:
        assert started.returncode == 0, started.stderr[-3000:]
        yield daemon_pids()
    finally:
        cluster("stop")


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    work = workdir(tmp_path_factory.mktemp("local"))
    run = subprocess.run([SNAKEMAKE, *TARGETS, "-j2", "--configfile", "two.yaml"], cwd=work, env=ENV,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-3000:]
    return work


@pytest.fixture(scope="module")
def slurm_run(slurm_cluster, local_run, tmp_path_factory):
    """The two scenarios through the SLURM profile; KILLED's simulation cancelled once it has a checkpoint."""
    work = workdir(tmp_path_factory.mktemp("slurm"))
    begin = time.time()
    log = open(work / "snakemake.log", "w")
    job = subprocess.Popen([SNAKEMAKE, *TARGETS, "--profile", "workflow/profiles/slurm", "--configfile", "two.yaml",
                            "--default-resources", "slurm_partition=local",
                            "--slurm-init-seconds-before-status-checks", "5", "--slurm-keep-successful-logs",
                            "--latency-wait", "5"],
                           cwd=work, env=ENV, stdout=log, stderr=subprocess.STDOUT, text=True)
    checkpoint = work / f"results/{KILLED}/checkpoint.npz"
    deadline = time.time() + 600
    while not checkpoint.exists() and time.time() < deadline and job.poll() is None:
        time.sleep(0.2)
    time.sleep(3)                                   # a few checkpoints further (one a second)
    comment = f"rule_simulate_collapse_wildcards_{KILLED}"
    running = subprocess.run(["squeue", "-h", "-t", "running", "-o", "%i|%k"], capture_output=True, text=True,
                             env=ENV, check=True).stdout.split()
    cancelled = [line.split("|")[0] for line in running if line.split("|")[1].strip() == comment]
    assert len(cancelled) == 1, running
    subprocess.run(["scancel", cancelled[0]], env=ENV, check=True)
    try:
        job.wait(timeout=1200)
    finally:
        if job.poll() is None:
            job.kill()
        log.close()
    output = (work / "snakemake.log").read_text()
    assert job.returncode == 0, output[-5000:]
    run_id = re.search(r"SLURM run ID: (\S+)", output).group(1)
    wall = time.time() - begin
    print(f"SLURM run: {wall:.0f} s, run ID {run_id}, cancelled job {cancelled[0]}")
    return {"work": work, "output": output, "run_id": run_id, "cancelled": cancelled[0], "wall": wall}


def jobs_of(run):
    """``[(jobid, state, comment, reqcpus, reqmem, timelimit)]`` of the run's SLURM jobs, from sacct."""
    fields = "JobIDRaw,State,Comment,ReqCPUS,ReqMem,Timelimit"
    return [tuple(row) for row in sacct("--name", run["run_id"], "--format", fields)]


def test_every_job_ran_as_a_slurm_job(slurm_run):
    jobs = jobs_of(slurm_run)
    submitted = re.findall(r"has been submitted with SLURM jobid (\d+)", slurm_run["output"])
    assert sorted(submitted) == sorted(job[0] for job in jobs)
    rules = [re.match(r"rule_(\w+?)(_wildcards_|$)", job[2]).group(1) for job in jobs]
    # one job per rule instance, the cancelled simulation twice
    assert sorted(rules) == sorted(["mesh_column"] * 2 + ["simulate_collapse"] * 3 + ["metrics_table"])
    assert "Execute 0 jobs" not in slurm_run["output"] and "Finished jobid" in slurm_run["output"]
    for name in SCENARIOS:   # the rules' own logs and benchmark records were written on the node
        for rule in ("mesh_column", "simulate_collapse"):
            assert (slurm_run["work"] / f"logs/{rule}/{name}.tsv").exists()


def test_declared_threads_memory_and_runtime_reached_slurm(slurm_run):
    declared = declared_resources(slurm_run["work"])
    for jobid, state, comment, cpus, mem, limit in jobs_of(slurm_run):
        rule = re.match(r"rule_(\w+?)(_wildcards_|$)", comment).group(1)
        threads, mem_mb, runtime = declared[rule]
        assert int(cpus) == threads, (rule, cpus)
        assert mem == f"{mem_mb}M", (rule, mem)
        hours, minutes, seconds = (int(x) for x in limit.split(":"))
        assert 60 * hours + minutes == runtime and seconds == 0, (rule, limit)


def test_outputs_equal_those_of_a_local_run(slurm_run, local_run):
    here = pd.read_csv(slurm_run["work"] / "results/metrics.csv").set_index("scenario")
    there = pd.read_csv(local_run / "results/metrics.csv").set_index("scenario")
    assert list(here.index) == list(there.index) == list(SCENARIOS)
    assert list(here.columns) == list(there.columns)
    for column in here.columns:
        if column == "wall_time":
            continue
        if pd.api.types.is_float_dtype(here[column]):
            assert here[column].to_numpy() == pytest.approx(there[column].to_numpy(), rel=1e-9, abs=1e-12), column
        else:
            assert list(here[column]) == list(there[column]), column


def test_a_cancelled_job_is_retried_and_resumes_from_its_checkpoint(slurm_run):
    states = {jobid: (state, comment) for jobid, state, comment, *_ in jobs_of(slurm_run)}
    assert states[slurm_run["cancelled"]][0].startswith("CANCELLED")      # "CANCELLED by 0"
    retried = [jobid for jobid, (state, comment) in states.items()
               if comment == f"rule_simulate_collapse_wildcards_{KILLED}" and jobid != slurm_run["cancelled"]]
    assert len(retried) == 1 and states[retried[0]][0] == "COMPLETED"
    assert int(retried[0]) > int(slurm_run["cancelled"])
    others = [state for jobid, (state, comment) in states.items() if jobid != slurm_run["cancelled"]]
    assert others == ["COMPLETED"] * len(others)
    log = (slurm_run["work"] / f"logs/simulate_collapse/{KILLED}.log").read_text()
    step = int(re.search(r"resumed from \S+ at step (\d+)", log).group(1))
    steps = int(re.search(r"(\d+) steps, \d+ \w+ iterations", log).group(1))
    assert 0 < step < steps and "1 restarts" in log
    assert not (slurm_run["work"] / f"results/{KILLED}/checkpoint.npz").exists()
    print(f"cancelled SLURM job {slurm_run['cancelled']}, retried as {retried[0]}, resumed at step {step}")


# Last: it stops the cluster.
def test_stopping_the_cluster_leaves_no_daemon(slurm_cluster, slurm_run):
    pids = slurm_cluster
    # munged may be the machine's own (then not the script's to stop)
    assert set(DAEMONS) - {"munged"} <= set(pids) and all(alive(pid) for pid in pids.values())
    stopped = cluster("stop")
    assert stopped.returncode == 0, stopped.stderr
    assert [name for name, pid in pids.items() if alive(pid)] == []
    assert daemon_pids() == {}
    assert cluster("status").returncode != 0

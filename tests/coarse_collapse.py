"""The coarse mu(I) collapse that tests of several folders share (its run is the ``coarse_run`` fixture of
tests/conftest.py), comparing two runs, and the simulation script run as a subprocess."""
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIMULATE = os.path.join(ROOT, "workflow", "scripts", "simulate_collapse.py")
#: a coarse mu(I) collapse: 60 fixed steps of 2 ms (the mechanics tests count steps), three remeshes, about 2 s
COARSE = dict(law="mu_i", h_min=0.02, h_max=0.04, dt=0.002, dt_control="fixed", min_iterations=20, t_max=0.12,
              snapshot_times=[0.05])
#: quantities that differ between identical runs (wall-clock time, the restart count, and the linear solves,
#: which count the attempts a remedy discarded)
NOT_COMPARED = {"wall_time", "factorisation_time", "back_substitution_time", "cost_floor_ratio", "restarts",
                "factorisations", "back_substitutions"}


def assert_same_run(a_series, a_metrics, b_series, b_metrics):
    for name, values in a_series.items():
        if name != "wall_time":
            assert np.array_equal(np.asarray(values), np.asarray(b_series[name])), name
    for name, value in a_metrics.items():
        if name not in NOT_COMPARED:
            assert value == b_metrics[name], name


def simulate(*args, **kwargs):
    return subprocess.Popen([sys.executable, SIMULATE, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, **kwargs)

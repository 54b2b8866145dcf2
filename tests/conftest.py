import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from solver import runtime  # noqa: E402  (thread variables, netCDF4 before dolfinx, logging)

runtime.configure()

import pytest  # noqa: E402

from coarse_collapse import COARSE  # noqa: E402
from solver.collapse.scenario import Scenario  # noqa: E402
from solver.collapse.simulation import CollapseSimulation  # noqa: E402


@pytest.fixture(scope="session")
def coarse_run():
    """One coarse collapse (tests/coarse_collapse.py), run once for the session; read, never modified."""
    return CollapseSimulation(Scenario(**COARSE)).run()

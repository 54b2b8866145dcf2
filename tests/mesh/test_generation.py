"""solver.mesh.generation: a self-intersecting boundary refused before gmsh, and the watchdog of a call that does
not return."""
import subprocess
import sys

import numpy as np
import pytest

from solver.mesh import generation
from solver.mesh.tags import FREE_SURFACE


@pytest.mark.unit
def test_a_self_intersecting_boundary_is_refused_before_gmsh():
    size = generation.SizeField(np.array([-1.0, 2.0]), np.array([-1.0, 2.0]), np.full((2, 2), 0.2))
    kinds = np.full(4, FREE_SURFACE)
    with pytest.raises(ValueError, match=r"polygon must be simple: its segments 0 .* and 2 .* meet"):
        generation.polygon_source(np.array([[0, 0], [1, 1], [1, 0], [0, 1]], dtype=float), kinds, size)


@pytest.mark.unit
def test_a_call_that_does_not_return_ends_the_process_with_a_message():
    code = ("import time; from solver.mesh import generation\n"
            "with generation.watchdog(0.3, 'remesh of test'):\n    time.sleep(30)\nprint('returned')")
    job = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert job.returncode == generation.WATCHDOG_EXIT_STATUS == 3
    assert "remesh of test (no return within 0.3 s)" in job.stderr and "returned" not in job.stdout

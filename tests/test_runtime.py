"""The process set-up (solver.runtime): thread variables, the netCDF4/DOLFINx order, the BLAS in use."""
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.unit


def test_configure_sets_single_threaded_pools_and_loads_netcdf_before_dolfinx():
    code = ("import os, sys\n"
            "os.environ.pop('OMP_NUM_THREADS', None); os.environ.pop('OPENBLAS_NUM_THREADS', None)\n"
            "import solver\n"
            "assert 'dolfinx' not in sys.modules and 'netCDF4' not in sys.modules   # import solver loads nothing\n"
            "from solver import runtime\n"
            "runtime.configure(); runtime.configure()\n"
            "print(os.environ['OMP_NUM_THREADS'], os.environ['OPENBLAS_NUM_THREADS'], runtime.netcdf_after_dolfinx())\n")
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["1", "1", "False"]


def test_the_blas_and_lapack_in_use_are_named():
    import numpy  # noqa: F401
    from petsc4py import PETSc  # noqa: F401

    from solver import runtime
    libraries = runtime.blas_libraries()
    assert any("blas" in os.path.basename(path) for path in libraries), libraries
    assert any("lapack" in os.path.basename(path) for path in libraries), libraries
    assert not any("scalapack" in path or "CombBLAS" in path for path in libraries)

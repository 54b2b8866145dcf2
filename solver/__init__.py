"""Viscoplastic granular flow (Ionescu, Mangeney, Bouchut & Roche 2015) on DOLFINx 0.5.

Public API::

    from solver import (Rheology, gravity_vector, ViscoplasticProblem, AlgorithmSettings,
                        CoulombFriction, NoSlip, Velocity, FrictionlessSlip, StressFree, Traction)

See README.md for an example on a user's own mesh.
"""
import os as _os
import sys as _sys

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

# dolfinx sets RTLD_GLOBAL when imported (and leaves it set): the netCDF4
# wheel's own HDF5 would then bind to the system HDF5 that dolfinx loads,
# and writing a compressed file segfaults.  Loaded first, it keeps its own.
#: True if netCDF4 was first imported after dolfinx (then writing NetCDF would crash; see solver.archive)
NETCDF_AFTER_DOLFINX = "dolfinx" in _sys.modules and "netCDF4" not in _sys.modules
try:
    import netCDF4 as _netCDF4  # noqa: F401
except ImportError:  # the archive is optional for the solver itself
    pass

from .boundary import (CoulombFriction, FrictionlessSlip, NoPenetration, NoSlip,  # noqa: E402
                       StressFree, Traction, Velocity)
from .errors import ConvergenceError, ParameterError  # noqa: E402
from .rheology import TABLE1, Rheology, gravity_vector  # noqa: E402
from .viscoplastic import AlgorithmSettings, SolveResult, ViscoplasticProblem  # noqa: E402

__all__ = ["Rheology", "gravity_vector", "TABLE1", "ViscoplasticProblem", "AlgorithmSettings",
           "SolveResult", "CoulombFriction", "FrictionlessSlip", "NoPenetration", "NoSlip",
           "StressFree", "Traction", "Velocity", "ConvergenceError", "ParameterError"]

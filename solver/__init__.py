"""Viscoplastic granular flow (Ionescu, Mangeney, Bouchut & Roche 2015) on DOLFINx 0.5.

Public API::

    from solver import (Rheology, gravity_vector, ViscoplasticProblem, AlgorithmSettings,
                        CoulombFriction, NoSlip, Velocity, FrictionlessSlip, StressFree, Traction, meshes,
                        sample, sample_line)

``sample(function, points)`` gives a function's values at points, shape
(n, value size), NaN outside the mesh; ``sample_line(function, start, end, n)``
a profile along a segment (:mod:`solver.mesh.sampling`).

Subpackages, each importing only those before it:

- :mod:`solver.physics`: constitutive laws (one function per equation), Table 1, rheology, boundary kinds;
- :mod:`solver.mesh`: facet tags, geometry helpers, gmsh meshing, field transfer, motion, simple meshes;
- :mod:`solver.alg`: the augmented Lagrangian iteration (settings, forms, Coulomb part, operator, problem);
- :mod:`solver.collapse`: the collapse experiment (scenario, config, domain, recovery, checkpoints, run);
- :mod:`solver.io`: the NetCDF archive;
- :mod:`solver.verification`: exact solutions and layer problems.

Importing :mod:`solver` loads nothing heavy (the names above are imported
on first use) and changes no process state: scripts call
:func:`solver.runtime.configure` first (thread variables, the netCDF4 /
DOLFINx load order, logging).  See README.md ("Using the solver on your own mesh") for an example on a user's own mesh.
"""
import importlib as _importlib

#: public name -> module that defines it (imported on first access, PEP 562)
_EXPORTS = {
    **dict.fromkeys(("CoulombFriction", "FrictionlessSlip", "NoPenetration", "NoSlip", "StressFree", "Traction",
                     "Velocity"), "solver.physics.boundary"),
    **dict.fromkeys(("ConvergenceError", "ParameterError"), "solver.errors"),
    **dict.fromkeys(("Rheology",), "solver.physics.rheology"),
    **dict.fromkeys(("TABLE1", "gravity_vector"), "solver.physics.parameters"),
    **dict.fromkeys(("AlgorithmSettings", "SolveResult"), "solver.alg.settings"),
    **dict.fromkeys(("ViscoplasticProblem",), "solver.alg.problem"),
    **dict.fromkeys(("sample", "sample_line"), "solver.mesh.sampling"),
}
#: public submodules under their short names
_MODULES = {"meshes": "solver.mesh.simple", "exact": "solver.verification.exact", "runtime": "solver.runtime"}

__all__ = sorted(_EXPORTS) + sorted(_MODULES)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(_importlib.import_module(_EXPORTS[name]), name)
    if name in _MODULES:
        return _importlib.import_module(_MODULES[name])
    raise AttributeError(f"module 'solver' has no attribute {name!r}")


def __dir__():
    return __all__

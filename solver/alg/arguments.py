"""The arguments of :class:`~solver.alg.problem.ViscoplasticProblem`, checked when it is built.

Each bad argument is refused by a :class:`~solver.errors.ParameterError`
naming it, before any space or form exists: otherwise a wrong type surfaces
as an ``AttributeError`` or a UFL error deep in the set-up, and a NaN as an
iteration that runs to ``max_iterations`` on NaN residuals.  The rules of a
condition's own data (a lid's speed, a traction, a friction coefficient)
are its class's (:mod:`solver.physics.boundary`), of the settings
:class:`~solver.alg.settings.AlgorithmSettings`'.
"""
from __future__ import annotations

import numbers

import numpy as np
from dolfinx import mesh as dmesh
from dolfinx.cpp import mesh as cpp_mesh

from solver.alg.settings import AlgorithmSettings
from solver.errors import require, require_positive
from solver.physics import boundary as bc_kinds
from solver.physics.parameters import finite_pair
from solver.physics.rheology import Rheology


#: Facet tags: Python's (``dolfinx.mesh.meshtags``) or C++'s, as a mesh file's reader returns them.
_MESH_TAGS = (dmesh.MeshTagsMetaClass, *(getattr(cpp_mesh, f"MeshTags_{kind}") for kind in ("int8", "int32", "int64")
                                        if hasattr(cpp_mesh, f"MeshTags_{kind}")))


def check_arguments(mesh, facet_tags, rheology, boundary_conditions, density, gravity, body_force, dt, settings):
    """Refuse a bad argument of the problem (:class:`ParameterError` naming it); return gravity as an array (2,)."""
    require(density is not None, "density", density,
            "required keyword argument: pass the material density rho in kg/m^3, e.g. density=1550.0")
    require(gravity is not None, "gravity", gravity,
            "required keyword argument: pass the body acceleration (f_x, f_y) in m/s^2, "
            "e.g. gravity=gravity_vector(theta_deg) or gravity=(0.0, 0.0)")
    require(isinstance(mesh, dmesh.Mesh), "mesh", mesh, "must be a 2-D dolfinx.mesh.Mesh")
    require(mesh.comm.size == 1, "MPI size", mesh.comm.size, "the solver runs in serial")
    require(mesh.topology.dim == 2, "mesh dimension", mesh.topology.dim, "must be 2")
    _check_facet_tags(mesh, facet_tags)
    require(isinstance(rheology, Rheology), "rheology", rheology, "must be a solver.Rheology")
    require_positive("density", density)
    gravity = finite_pair("gravity", gravity, "m/s^2")
    if body_force is not None:
        require(getattr(body_force, "ufl_shape", None) == (2,), "body_force", str(body_force)[:80],
                "must be None or a UFL vector expression of shape (2,), in N/m^3")
    if dt is not None:
        require_positive("dt", dt)
    require(settings is None or isinstance(settings, AlgorithmSettings), "settings", settings,
            "must be a solver.AlgorithmSettings (or None for the defaults)")
    _check_conditions(facet_tags, boundary_conditions)
    return gravity


def check_prescribed_velocities(constraints):
    """Refuse a ``Velocity`` part whose data, as interpolated, is not finite (a callable's NaN): the
    iteration would run on NaN residuals, and without gravity the velocity scale would be NaN."""
    for tag in constraints.velocity_functions:
        values = constraints.velocity_values(tag)       # at the part's nodes only: the data is used there
        bad = int(np.sum(~np.isfinite(values).any(axis=1)))
        require(bad == 0, f"boundary_conditions[{tag}].value", "a callable",
                f"gives NaN or infinity at {bad} of the part's {len(values)} nodes: must give finite velocities (m/s)")


def _check_facet_tags(mesh, facet_tags):
    require(isinstance(facet_tags, _MESH_TAGS), "facet_tags", facet_tags,
            "must be the dolfinx.mesh.MeshTags of the mesh's facets")
    fdim = mesh.topology.dim - 1
    require(facet_tags.dim == fdim, "facet_tags.dim", facet_tags.dim, f"must be {fdim}: the tags are of facets")
    require(np.issubdtype(facet_tags.values.dtype, np.integer), "facet_tags.values", facet_tags.values.dtype.name,
            "must be integer tags")
    index_map = mesh.topology.index_map(fdim)
    count = index_map.size_local + index_map.num_ghosts if index_map is not None else 0
    require(len(facet_tags.indices) == 0 or facet_tags.indices.max() < count, "facet_tags", facet_tags,
            f"tags facets the mesh does not have (it has {count}): tags of another mesh?")


def _check_conditions(facet_tags, conditions):
    require(isinstance(conditions, dict), "boundary_conditions", type(conditions).__name__,
            "must be a dict {facet tag: condition}")
    present = set(np.unique(facet_tags.values).tolist())
    for tag, condition in conditions.items():
        require(isinstance(tag, numbers.Integral) and not isinstance(tag, bool), f"boundary_conditions[{tag!r}]",
                type(condition).__name__, "the key must be an integer facet tag")
        bc_kinds.check_condition(tag, condition)
        require(tag in present, f"boundary_conditions[{tag}]", type(condition).__name__,
                f"facet tag {tag} is not in the mesh's facet tags {sorted(present)}")

"""The Dirichlet constraints of step 1: adherence, prescribed velocity, no penetration.

``NoSlip`` and ``Velocity`` parts fix both velocity components;
``FrictionlessSlip`` and ``CoulombFriction`` parts fix the normal one
(``u.n = 0``, imposed on one component, so the part must be straight and
axis aligned).  A moving constraint -- the lifted gate -- changes the facets
of its part during a run (:meth:`DirichletConstraints.set_part_facets`); the
pressure is then determined or not depending on whether any exterior facet
is left free.
"""
from __future__ import annotations

import numpy as np
from dolfinx import fem

from solver.errors import require
from solver.mesh import geometry
from solver.physics import boundary as bc_kinds

#: The conditions whose facets can change after construction (no boundary integral of their own).
MOVABLE = (bc_kinds.NoSlip, bc_kinds.Velocity, bc_kinds.FrictionlessSlip)


class DirichletConstraints:
    """The ``dolfinx`` Dirichlet conditions of every part that constrains the velocity, by facet tag.

    Args:
        W: the mixed P2-P1 space of step 1.
        V: its collapsed P2 velocity space.
        facet_tags: the mesh's facet tags.
        boundary_conditions: ``{tag: condition}`` (checked by the problem).

    Attributes:
        normal_axis: ``{tag: (axis, sign)}`` of the outward normal of each
            non-empty no-penetration part (:func:`solver.mesh.geometry.axis_aligned_normal`).
        velocity_functions: ``{tag: V function}`` of the ``Velocity`` parts' data.
        pressure_is_determined: false when every exterior facet is constrained,
            so that the pressure is known up to a constant (fixed by a zero mean).
    """

    def __init__(self, W, V, facet_tags, boundary_conditions):
        self._W0, self._V, self._facet_tags = W.sub(0), V, facet_tags
        self._conditions = boundary_conditions
        self._facet_override = {}
        self.normal_axis = {}
        self.velocity_functions = {}
        self._by_tag = {}
        for tag, condition in boundary_conditions.items():
            if isinstance(condition, bc_kinds.CONSTRAINS_NORMAL):
                self._by_tag[tag] = self._dirichlet_bc(tag, condition, self.facets(tag))
        self._update_pressure_determination()

    @property
    def bcs(self):
        """The conditions in the order of the parts (later parts win at shared corner dofs)."""
        return list(self._by_tag.values())

    def facets(self, tag):
        """The facets of a part: as tagged, or as last set by :meth:`set_part_facets`."""
        if tag in self._facet_override:
            return self._facet_override[tag]
        return self._facet_tags.indices[self._facet_tags.values == tag]

    def free_facets(self):
        """The exterior facets that no part's tag covers (stress-free), as tagged: a part moved by
        :meth:`set_part_facets` (a rising gate) keeps all its tagged facets here."""
        tags = self._facet_tags
        covered = tags.indices[np.isin(tags.values, list(self._conditions))]
        return np.setdiff1d(geometry.exterior_facets(self._V.mesh), covered)

    def set_part_facets(self, tag, facets):
        """Move a ``NoSlip``, ``Velocity`` or ``FrictionlessSlip`` part to other facets."""
        condition = self._conditions.get(tag)
        require(isinstance(condition, MOVABLE),
                "tag", tag, "set_part_facets applies to NoSlip, Velocity or FrictionlessSlip parts")
        self._facet_override[tag] = np.asarray(facets, dtype=np.int32)
        self._by_tag[tag] = self._dirichlet_bc(tag, condition, self._facet_override[tag])
        self._update_pressure_determination()

    def velocity_values(self, tag):
        """(n, 2) data of the ``Velocity`` part ``tag`` at its nodes (m/s; interpolated on the whole space, used
        on the part)."""
        dofs = fem.locate_dofs_topological(self._V, self._V.mesh.topology.dim - 1, self.facets(tag))
        return self.velocity_functions[tag].x.array.reshape(-1, 2)[dofs]

    def largest_prescribed_speed(self):
        """``max |u|`` (m/s) of the ``Velocity`` parts' data at their nodes; 0 without a ``Velocity`` part."""
        return max((float(np.linalg.norm(self.velocity_values(tag), axis=1).max(initial=0.0))
                    for tag in self.velocity_functions), default=0.0)

    def set_velocity(self, tag, value):
        """Change the data of a ``Velocity`` part (m/s: two numbers or a callable ``x -> (2, N)``)."""
        require(tag in self.velocity_functions, "tag", tag, "is not a Velocity boundary part")
        self._interpolate_velocity(self.velocity_functions[tag], value, tag)

    def _dirichlet_bc(self, tag, condition, facets):
        """The Dirichlet condition of a part: both components, or the normal one."""
        W0, V = self._W0, self._V
        fdim = V.mesh.topology.dim - 1
        if isinstance(condition, (bc_kinds.NoSlip, bc_kinds.Velocity)):
            dofs = fem.locate_dofs_topological((W0, V), fdim, facets)
            # a moved Velocity part keeps its data function (and the data set on it)
            value = self.velocity_functions.get(tag)
            if value is None:
                value = fem.Function(V)
                if isinstance(condition, bc_kinds.Velocity):
                    self.velocity_functions[tag] = value
                    self._interpolate_velocity(value, condition.value, tag)
            return fem.dirichletbc(value, dofs, W0)
        if len(facets):
            self.normal_axis[tag] = geometry.axis_aligned_normal(V.mesh, facets, tag)
        axis = self.normal_axis.get(tag, (0, 1))[0]  # an empty part constrains nothing
        Va, _ = W0.sub(axis).collapse()
        dofs = fem.locate_dofs_topological((W0.sub(axis), Va), fdim, facets)
        return fem.dirichletbc(fem.Function(Va), dofs, W0.sub(axis))

    def _update_pressure_determination(self):
        constrained = set()
        for tag in self._by_tag:
            constrained.update(self.facets(tag).tolist())
        exterior = set(geometry.exterior_facets(self._V.mesh).tolist())
        self.pressure_is_determined = not exterior.issubset(constrained)

    @staticmethod
    def _interpolate_velocity(function, value, tag):
        if callable(value):
            function.interpolate(value)
        else:
            v = np.asarray(value, dtype=float)
            require(v.shape == (2,), f"boundary_conditions[{tag}].value", value,
                    "must be two numbers (m/s) or a callable x -> (2, N) array")
            function.interpolate(lambda x: np.tile(v[:, None], (1, x.shape[1])))

r"""The rules of a Coulomb part's friction augmentation ``r_f`` (Pa s/m): one class per rule, chosen once.

Step 1 of the ALG (31) carries the penalty ``int r_f u_T v_T ds`` of the
splitting ``u_T = delta`` on each Coulomb part; ``r_f`` changes the path of
the iteration, not its fixed point.  A part's rule is chosen once, when the
problem is built (:func:`friction_augmentation_for`), and passed to the
:class:`~solver.alg.coulomb.CoulombBoundary`, which asks it for values:

* :class:`FixedFrictionAugmentation`: a value given by the condition
  (``CoulombFriction.r_f``) or by the settings (``AlgorithmSettings.r_f``);
* :class:`VolumeFrictionAugmentation`: ``r / h_b`` with ``h_b`` the mean
  facet length of the part, so that the boundary term weighs like the volume
  term (the paper's, with a uniform ``r``);
* :class:`LocalVolumeFrictionAugmentation`: ``r_c / h_c`` cell by cell with
  the local augmentation (``r_c`` the cell's r, ``h_c`` its smallest
  altitude);
* :class:`SpectralFrictionAugmentation`: facet by facet from the facet
  length and the depth of material above it
  (:func:`~solver.alg.augmentation.spectral_friction_augmentation`), and
  ``r_c / h_c`` without a time step.

The first two are uniform (a ``fem.Constant`` in the step-1 form); the last
two are ``local``: set cell by cell before each assembly of the operator.
"""
from __future__ import annotations

import numpy as np

from solver.alg.augmentation import spectral_friction_augmentation
from solver.mesh import geometry


class FixedFrictionAugmentation:
    """A uniform r_f given as such (Pa s/m): the condition's or the settings'."""

    local = False

    def __init__(self, value):
        self.value = float(value)

    def uniform_value(self, r, mean_facet_length):
        """The part's uniform r_f (Pa s/m)."""
        return self.value


class VolumeFrictionAugmentation:
    """``r / h_b`` (Pa s/m): the boundary term of step 1 weighs like the volume term (uniform r)."""

    local = False

    def uniform_value(self, r, mean_facet_length):
        """The part's uniform r_f (Pa s/m) from the uniform r (Pa s) and the mean facet length h_b (m)."""
        return r / mean_facet_length


class LocalVolumeFrictionAugmentation(VolumeFrictionAugmentation):
    """``r_c / h_c`` cell by cell (Pa s/m): the local augmentation's r seen through the cell's height.

    Until the first :meth:`cell_values` the part holds the uniform ``r / h_b``."""

    local = True

    def prepare(self, mesh, facets, free_facets):
        """Learn the part's geometry (nothing for this rule)."""

    def cell_values(self, cell_r, cell_heights, density, dt):
        """r_f (Pa s/m) of every cell from its r (Pa s) and smallest altitude (m)."""
        return cell_r / cell_heights


class SpectralFrictionAugmentation(LocalVolumeFrictionAugmentation):
    """Facet by facet from the spectrum of the slip velocity's sub-problem: about ``r / h_b`` under deep
    material, the film's own scale under a film (:func:`~solver.alg.augmentation.spectral_friction_augmentation`).
    Without a time step (a steady problem) the cells' ``r_c / h_c``."""

    def prepare(self, mesh, facets, free_facets):
        """The facets' ends, their cells and the stress-free surface: the depth of material above a facet."""
        self._mesh = mesh
        self._facet_ends = geometry.facet_nodes(mesh, facets)
        self._facet_cells = geometry.facet_cells(mesh, facets)
        self._free_ends = geometry.facet_nodes(mesh, np.asarray(free_facets, dtype=np.int64))

    def cell_values(self, cell_r, cell_heights, density, dt):
        """r_f (Pa s/m) of every cell: the spectral value on the cells of the part's facets."""
        values = super().cell_values(cell_r, cell_heights, density, dt)
        if dt is not None:
            x = self._mesh.geometry.x[:, :2]
            a, b = x[self._facet_ends[:, 0]], x[self._facet_ends[:, 1]]
            depth = geometry.distances_to_segments(0.5 * (a + b), x[self._free_ends[:, 0]], x[self._free_ends[:, 1]])
            values[self._facet_cells] = spectral_friction_augmentation(
                cell_r[self._facet_cells], density, dt, np.linalg.norm(b - a, axis=1), depth)
        return values


#: The rule of each ``(AlgorithmSettings.friction_augmentation, AlgorithmSettings.augmentation)``.
RULE_CLASSES = {("volume", "uniform"): VolumeFrictionAugmentation, ("volume", "local"): LocalVolumeFrictionAugmentation,
                ("spectral", "uniform"): SpectralFrictionAugmentation,
                ("spectral", "local"): SpectralFrictionAugmentation}


def friction_augmentation_for(condition, settings):
    """The rule of a Coulomb part's r_f: the condition's value, else the settings' ``r_f``, else the rule of
    ``(settings.friction_augmentation, settings.augmentation)`` (:data:`RULE_CLASSES`)."""
    given = condition.r_f or settings.r_f
    if given:
        return FixedFrictionAugmentation(given)
    return RULE_CLASSES[settings.friction_augmentation, settings.augmentation]()

"""Named presets of a collapse's numerics: the scenario key ``numerics`` selects one.

A preset is a set of values of scenario keys, applied when a scenario is
built from its entries (a config entry, ``Scenario(numerics="paper")``,
:meth:`Scenario.replace`) to the keys the entries do not set themselves: an
entry may take the paper's scheme and change one of its values.  Every value
is then recorded explicitly (``Scenario.as_dict``), so an archive says what
ran whatever a preset becomes.

* ``default``: the defaults of :class:`~solver.collapse.scenario.Scenario`
  (this project's numerics: Gauss-point multipliers, the optimality
  residuals to residual_tol 1e-2, the local augmentation, Nesterov's acceleration,
  Courant steps).
* ``paper``: the scheme of the paper (Section 3 and Appendix 7.2): the
  multipliers at the DG1 vertices, the relative increments of the iterates
  as the stopping rule with at least 60 iterations a step, a uniform
  r = 100 Pa s, r_f = r / h_b on the bed and the wall, the plain ALG2
  (no acceleration, no relaxation of p), fixed steps of 1 ms.  The paper
  gives no number for "small enough" increments: increment_tol = 1e-3 is ours
  (the default's value of that key, unused by the default's stopping rule).
"""
from __future__ import annotations

from types import MappingProxyType

#: preset name -> {scenario key: value}; "default" is filled in from the Scenario's defaults (see below).
_PAPER = dict(multiplier_points="vertices", stopping="increments", increment_tol=1e-3, min_iterations=60,
              augmentation="uniform",
              r=100.0, friction_augmentation="volume", accelerator="none", pressure_relaxation=1.0,
              dt_control="fixed", dt=1e-3)

#: The keys some preset sets: a preset gives all of them (``default``: their defaults), so that changing a
#: scenario's preset changes every one of them.
PRESET_KEYS = tuple(_PAPER)


def presets(defaults):
    """``{name: {key: value}}`` of every preset over PRESET_KEYS; ``defaults``: the Scenario's defaults."""
    return MappingProxyType({"default": {key: defaults[key] for key in PRESET_KEYS}, "paper": dict(_PAPER)})

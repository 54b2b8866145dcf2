r"""The energy budget of a collapse: where the work of gravity goes, step by step.

Each step records the rates of :class:`solver.alg.power.Powers` (the momentum equation (26) tested with
the step's own velocity; the equations are there) as the time series
:data:`~solver.fields.POWER_SERIES` (W/m): gravity's work, the viscous and the plastic dissipation, the
Coulomb friction's at the bed and at the upper wall (the frictionless gate does no work), and backward
Euler's numerical dissipation; and ``mesh_kinetic_energy_change``, the kinetic energy the step's mesh move
and remesh changed (E_k after them minus E_k at the solve: the transfer of the velocity).  Summed over the
steps (:func:`budget`),

    gravity's work = E_k(t) + the dissipated energies - the mesh's change of E_k + the unbalanced forces' work,

the last the work of the forces the step solver leaves unbalanced (the residual rule bounds them); and
E_p(0) - E_p(t) of the moved mesh differs from gravity's work by the difference between the P1 move of
the vertices and the P2 velocity.  Used by :meth:`solver.collapse.domain.MaterialDomain.step_rates` (the
record) and by the study (the ladders' energy table).
"""
from __future__ import annotations

import numpy as np

from solver.errors import require
from solver.fields import POWER_SERIES
from solver.mesh.geometry import signed_triangle_areas
from solver.mesh.tags import BED, WALL

#: The dissipation rates of :data:`~solver.fields.POWER_SERIES` (all but gravity's work).
DISSIPATIONS = tuple(name for name in POWER_SERIES if name != "gravity_power")

#: The series of the friction rate of a Coulomb part, by its tag.
FRICTION_SERIES = {BED: "bed_friction_dissipation", WALL: "wall_friction_dissipation"}


def power_record(powers):
    """The :data:`~solver.fields.POWER_SERIES` values of a step from its :class:`solver.alg.power.Powers`."""
    out = dict(gravity_power=powers.gravity, viscous_dissipation=powers.viscous,
               plastic_dissipation=powers.plastic, time_discretisation_dissipation=powers.time_discretisation,
               **{name: 0.0 for name in FRICTION_SERIES.values()})
    for tag, rate in powers.friction.items():
        out[FRICTION_SERIES[tag]] += rate
    return out


def budget(ds):
    """The energy budget of a run from its time series (an archive's :class:`xarray.Dataset`, or a
    :class:`~solver.collapse.simulation.CollapseResult`'s ``time_series``) with the
    :data:`~solver.fields.POWER_SERIES`), J/m at each step's end (the rates times dt, summed):

    - ``released`` (E_p(0) - E_p(t), of the moved mesh), ``kinetic`` (E_k), ``gravity_work``;
    - each dissipated energy of :data:`DISSIPATIONS`, and ``dissipated`` their sum;
    - ``mesh_change``: the kinetic energy the mesh moves and remeshes changed (their transfer of the
      velocity), summed;
    - ``unbalanced`` = gravity_work - kinetic - dissipated + mesh_change: the work of the forces the step
      solver left unbalanced (0 for exact steps);
    - ``geometric`` = released - gravity_work: the difference between the mesh's move (P1, at the vertices)
      and the P2 velocity's work.
    """
    dt = np.asarray(ds["dt"], float)
    out = dict(released=np.asarray(ds["potential_energy_released"], float),
               kinetic=np.asarray(ds["kinetic_energy"], float),
               gravity_work=np.cumsum(dt * np.asarray(ds["gravity_power"], float)))
    out["dissipated"] = np.zeros_like(dt)
    for name in DISSIPATIONS:
        out[name] = np.cumsum(dt * np.asarray(ds[name], float))
        out["dissipated"] = out["dissipated"] + out[name]
    out["mesh_change"] = np.cumsum(np.asarray(ds["mesh_kinetic_energy_change"], float))
    out["unbalanced"] = out["gravity_work"] - out["kinetic"] - out["dissipated"] + out["mesh_change"]
    out["geometric"] = out["released"] - out["gravity_work"]
    return out


#: The names the tables and the command line give the parts of gravity's work (and the work itself).
SHARE_LABELS = dict(gravity_work="work", kinetic="E_k", viscous_dissipation="viscous", plastic_dissipation="plastic",
                    bed_friction_dissipation="bed friction", wall_friction_dissipation="wall friction",
                    time_discretisation_dissipation="backward Euler", mesh_change="mesh's E_k change",
                    unbalanced="unbalanced forces")

#: The parts of gravity's work :func:`final_shares` gives: the kinetic energy left, the dissipations, the
#: mesh's change and the remainder; kinetic + dissipations - mesh_change + unbalanced = 1.
SHARES = ("kinetic", *DISSIPATIONS, "mesh_change", "unbalanced")


def has_budget(series):
    """True if a run's time series (an archive, or a result's ``time_series``) carry the budget's series."""
    return all(name in series for name in (*POWER_SERIES, "mesh_kinetic_energy_change"))


def final_shares(series):
    """``gravity_work`` (J/m) at the run's end and each part of :data:`SHARES` as a fraction of it (the
    mesh's change with its sign: negative where the moves and remeshes lost kinetic energy); all nan for
    a run recorded without the budget (an archive of before 2026-12-21)."""
    if not has_budget(series):
        return dict(gravity_work=float("nan"), **{name: float("nan") for name in SHARES})
    b = budget(series)
    work = float(b["gravity_work"][-1])
    return dict(gravity_work=work, **{name: float(b[name][-1]) / work for name in SHARES})


def dissipation_density(snapshot):
    """The cells' internal dissipation density sigma':D = 2 ||sigma'|| ||D|| (W/m^3) of a stored state (one of
    :func:`solver.io.archive.snapshot_meshes`: cell means of ``stress_norm`` and ``strain_rate_norm``), the
    flowing law's (7), whose sigma' is coaxial with D."""
    return 2.0 * snapshot["face"]["stress_norm"] * snapshot["face"]["strain_rate_norm"]


def dissipation_area(snapshot, fraction):
    """The smallest area (m^2 per metre of width) of a stored state's cells that holds ``fraction`` of its
    internal dissipation rate, and that rate (W/m): ``(area, rate)``.

    ``snapshot`` is one of :func:`solver.io.archive.snapshot_meshes`, its density
    :func:`dissipation_density`.  A flow that localises into bands a few cells wide has this area shrink with
    the mesh; a resolved one keeps it.
    """
    require(0.0 < fraction <= 1.0, "fraction", fraction, "must be in (0, 1]")
    area = np.abs(signed_triangle_areas(np.column_stack([snapshot["x"], snapshot["y"]]), snapshot["triangles"]))
    density = dissipation_density(snapshot)
    order = np.argsort(-density, kind="stable")
    held = np.cumsum((density * area)[order])
    rate = float(held[-1]) if len(held) else 0.0
    if rate <= 0.0:
        return 0.0, rate
    cells = min(int(np.searchsorted(held, fraction * rate * (1.0 - 1e-12))) + 1, len(held))
    return float(area[order][:cells].sum()), rate

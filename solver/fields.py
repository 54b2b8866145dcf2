"""Registry of every output quantity: name -> (units, long name, CF standard name).

One place for the units and descriptions used by the NetCDF writer
(:mod:`solver.io.archive`), the metrics table and the figures, in the manner of
Thetis' ``field_defs``.  Units follow UDUNITS ("m s-1", "Pa s").

A CF ``standard_name`` is given only where the CF standard name table has a
name that means this quantity: ``time`` (canonical units s) for the times
since release.  None of the others has one, on purpose:

- the coordinates are slope-aligned laboratory coordinates (x along the
  bed, y normal to it); CF's ``projection_x_coordinate`` /
  ``projection_y_coordinate`` are horizontal map-projection coordinates of
  the Earth's surface, and ``height`` / ``altitude`` are vertical distances,
  which y and the surface height h (normal to an inclined bed) are not;
- CF's velocity, speed and pressure names each name their medium
  (``sea_water_x_velocity``, ``wind_speed``, ``air_pressure``); none is a
  granular material, and the viscosity, stress, yield and mu(I) fields have
  no CF name of a granular material either;
- solver diagnostics (iterations, residuals, wall time, counts) and the
  run's metrics are not geophysical quantities of the table.
"""
from __future__ import annotations

from typing import Dict, NamedTuple, Optional


class Field(NamedTuple):
    units: str
    long_name: str
    standard_name: Optional[str] = None     # CF standard name, only where the table defines this quantity

    def cf_attributes(self) -> Dict[str, str]:
        """``units``, ``long_name`` and (if any) ``standard_name``: the attributes of its NetCDF variable."""
        attributes = dict(units=self.units, long_name=self.long_name)
        if self.standard_name is not None:
            attributes["standard_name"] = self.standard_name
        return attributes


#: The time since release (s), of the steps and of each stored state: CF's ``time``.
TIME = Field("s", "time since release", "time")

#: The rates of a step's energy budget (:mod:`solver.collapse.energy`), W per metre of channel width.
POWER_SERIES: Dict[str, Field] = {
    "gravity_power": Field("W m-1", "rate of work of gravity int rho f.u dx, per unit channel width"),
    "viscous_dissipation": Field("W m-1", "viscous dissipation rate int 2 eta D:D dx, per unit channel width"),
    "plastic_dissipation": Field("W m-1", "plastic dissipation rate int (sigma' - 2 eta D):D dx (the yield "
                                          "stress's work), per unit channel width"),
    "bed_friction_dissipation": Field("W m-1", "Coulomb friction dissipation rate at the bed -int sigma_T u_T ds, "
                                               "per unit channel width"),
    "wall_friction_dissipation": Field("W m-1", "Coulomb friction dissipation rate at the upper wall "
                                                "-int sigma_T u_T ds, per unit channel width"),
    "time_discretisation_dissipation": Field("W m-1", "backward Euler's numerical dissipation rate "
                                                      "rho int |u - u_old|^2 dx / (2 dt), per unit channel width"),
}

#: Per-step diagnostics of a collapse run (one value per time step).
TIME_SERIES: Dict[str, Field] = {
    "time": TIME,
    "dt": Field("s", "time step"),
    "iterations": Field("1", "nonlinear iterations of the step solver: ALG iterations, or Newton steps"),
    "step_factorisations": Field("1", "factorisations of the step (the ALG's step-1 operator, or Newton matrices)"),
    "step_back_substitutions": Field("1", "back-substitutions of the step (ALG iterations, or Krylov iterations)"),
    "residual_strain_rate": Field("1", "final relative primal residual ||D(u) - gamma|| (paper's increments)"),
    "residual_stress": Field("1", "final relative dual residual r ||gamma^n - gamma^(n-1)|| (paper's increments)"),
    "residual_velocity": Field("1", "final relative velocity change (paper's increments)"),
    "residual_slip": Field("1", "final relative change of sigma_T (paper's increments)"),
    "residual_equilibrium": Field("m s-2", "final largest unbalanced force per unit mass of the momentum equation"),
    "residual_yield_limit": Field("m s-2", "final largest force per unit mass of the yield-limit error mu_s |p - p_bar|"),
    "residual_friction_threshold": Field("m s-2", "final largest force per unit mass of the Coulomb threshold error"),
    "residual_strain_rate_gap": Field("m s-1", "final largest h ||D(u) - gamma|| over the points"),
    "residual_slip_gap": Field("m s-1", "final largest |u_T - delta| over the Coulomb nodes"),
    "front_position": Field("m", "front position x_f from the upper wall"),
    "wall_thickness": Field("m", "thickness of the mass at the upper wall"),
    "kinetic_energy": Field("J m-1", "kinetic energy per unit channel width"),
    "mesh_kinetic_energy_change": Field("J m-1", "change of the kinetic energy by the step's mesh move and "
                                                 "remesh (E_k after them minus E_k at the solve), per unit "
                                                 "channel width"),
    "potential_energy_released": Field("J m-1", "potential energy released since release, E_p(0) - E_p(t), "
                                                "per unit channel width"),
    "max_speed": Field("m s-1", "maximum velocity norm"),
    "area": Field("m2", "area of the material domain (mass / rho per unit width)"),
    "gate_height": Field("m", "height of the gate's lower edge above the bed"),
    "remeshed": Field("1", "1 if the domain was remeshed after this step"),
    "wall_time": Field("s", "elapsed wall-clock time"),
    **POWER_SERIES,
}

#: P1 fields at mesh vertices (UGRID location "node").
NODE_FIELDS: Dict[str, Field] = {
    "velocity_x": Field("m s-1", "velocity along the bed u_x"),
    "velocity_y": Field("m s-1", "velocity normal to the bed u_y"),
    "speed": Field("m s-1", "velocity norm |u|"),
    "pressure": Field("Pa", "pressure p"),
    "material_x": Field("m", "initial x position of the material now at this node"),
    "material_y": Field("m", "initial y position of the material now at this node"),
}

#: Cell means of the DG1 fields (UGRID location "face").
CELL_FIELDS: Dict[str, Field] = {
    "strain_rate_norm": Field("s-1", "strain rate norm ||D(u)|| (cell mean)"),
    "viscosity": Field("Pa s", "viscosity eta(||D||, p) (cell mean)"),
    "inertial_number": Field("1", "inertial number I, eq. (10) (cell mean)"),
    "friction_coefficient": Field("1", "friction coefficient mu(I), eq. (11) (cell mean)"),
    "yield_function": Field("Pa", "yield function F = ||sigma'|| - kappa (cell mean)"),
    "stress_norm": Field("Pa", "stress deviator norm ||sigma'|| (cell mean)"),
    "yield_limit": Field("Pa", "yield limit kappa = mu_s p + kappa0, eq. (9) (cell mean)"),
}

#: Scalars of one run (the metrics table).
METRICS: Dict[str, Field] = {
    "runout": Field("m", "runout distance r_f = x_f - r0"),
    "final_height": Field("m", "final thickness at the upper wall h_f"),
    "front_stop_time": Field("s", "stop time of the front t_f"),
    "end_time": Field("s", "time at the end of the run"),
    "mass_drift": Field("1", "relative change of the area (mass) at the end"),
    "max_mass_deviation": Field("1", "largest relative deviation of the area during the run"),
    "steps": Field("1", "time steps"),
    "total_iterations": Field("1", "nonlinear iterations of the step solver, all steps"),
    "remeshes": Field("1", "remeshings"),
    "wall_time": Field("s", "wall-clock time of the run"),
}

#: Optional scalars of one run: the cost of its linear algebra (issue: speed against error).
SOLVER_COSTS: Dict[str, Field] = {
    "factorisations": Field("1", "factorisations of the run (the ALG's step-1 operator, or Newton matrices)"),
    "back_substitutions": Field("1", "back-substitutions of the run (ALG iterations, or Krylov iterations)"),
    "factorisation_time": Field("s", "mean wall time of one factorisation of the step-1 operator"),
    "back_substitution_time": Field("s", "mean wall time of one back-substitution of step 1"),
    "cost_floor_ratio": Field("1", "wall time / (steps x (one factorisation + one back-substitution))"),
}

#: Optional scalars of one run: the remedies applied (solver.collapse) and the restarts from checkpoints.
RUN_EVENTS: Dict[str, Field] = {
    "time_step_cuts": Field("1", "steps retried as two steps of dt/2 after a failed solve"),
    "relaxed_retries": Field("1", "failed steps retried on a fresh mesh with the Coulomb normal stress relaxed"),
    "split_moves": Field("1", "mesh moves split in two with a remesh in between (inverted triangles)"),
    "fold_cuts": Field("1", "boundary folds cut below the mesh size (a triangle inverting, or the free surface "
                                 "crossing itself, however short the move)"),
    "fold_cut_area": Field("m2", "area added by the fold cuts (negative: material cut off), per unit width"),
    "touchdowns": Field("1", "remeshes of a moved domain whose free surface landed on the bed or the wall"),
    "closed_notches": Field("1", "free-surface vertices on the bed or the wall left out of a remeshed boundary "
                                 "(air notches under an overhang filled)"),
    "landings": Field("1", "free-surface vertices of an overhang put on the bed, its gap to the bed below the "
                           "mesh size (solver.mesh.landing)"),
    "landing_area": Field("m2", "area the landings filled under the overhangs, per unit width"),
    "area_given_back": Field("m2", "area given back to the free surface to keep the domain's at landings and "
                                   "remeshes (pockets filled, notches, the thinned free surface), per unit width"),
    "remesh_surface_change": Field("m2", "L1 change int |h_new - h_old| dx of the free surface h(x) made by the "
                                         "remeshes' new boundaries (landings, notches, thinning, the area kept), "
                                         "summed over the remeshes, per unit width"),
    "restarts": Field("1", "continuations from a checkpoint"),
}

SURFACE_HEIGHT = Field("m", "free-surface height h(x) above the bed")
BED_X = Field("m", "distance along the bed from the upper wall")
BED_Y = Field("m", "height above the bed")
SNAPSHOT_TIME = Field("s", "time of the stored state; its mesh is mesh<index>", "time")
INITIAL_AREA = Field("m2", "area of the initial column")

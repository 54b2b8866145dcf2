"""The figures of Ionescu et al. (2015), as a registry: which runs each needs and how it is drawn.

A figure names its runs by physics (:func:`study.selection.matching`): "the
paper's set-up with law = constant, eta = 1 and no gate", whatever the
scenario is called in the config and whatever its mesh or time step.  A
figure whose runs are not in the config is not drawn, and the report says so.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Optional, Tuple

from study import plots
from study.selection import matching

ETA1 = dict(law="constant", eta=1.0)
THETA0_TIMES = (0.06, 0.18, 0.3, 0.5, None)
THETA16_TIMES = (0.06, 0.15, 0.23, 0.3, 0.56, None)


@dataclass(frozen=True)
class PaperFigure:
    number: int
    topic: str
    kind: str                               # setup | fields | compare | profiles | layers
    caption: str
    roles: Dict[str, dict]                  # role -> physics values (study.selection.matching)
    times: Tuple[Optional[float], ...] = ()
    fields: Tuple[str, ...] = ()
    xs: Tuple[float, ...] = ()
    zoom: bool = True

    @property
    def name(self):
        return f"fig{self.number:02d}_{self.topic}"

    @property
    def title(self):
        """The title drawn over the figure, its caption in Snakemake's report."""
        return f"Figure {self.number}. {self.caption}"


FIGURES = [
    PaperFigure(1, "setup", "setup", "Set-up: the column, the gate, the bed and the measured r_f, h_f",
                {"theta0": {}, "theta16": {"theta": 16.0}}),
    PaperFigure(2, "mu_i_speed_theta0", "fields", "mu(I), theta = 0: the mass coloured by |u|",
                {"run": {}}, THETA0_TIMES, ("speed",)),
    PaperFigure(3, "mu_i_viscosity_theta0", "fields", "mu(I), theta = 0: viscosity eta(||D||, p)",
                {"run": {}}, THETA0_TIMES, ("viscosity",)),
    PaperFigure(4, "mu_i_strain_rate_pressure_theta0", "fields", "mu(I), theta = 0: strain rate and pressure",
                {"run": {}}, THETA0_TIMES, ("strain_rate_norm", "pressure")),
    PaperFigure(5, "mu_i_inertial_number_theta0", "fields", "mu(I), theta = 0: inertial number I and mu(I)",
                {"run": {}}, THETA0_TIMES, ("inertial_number", "friction_coefficient")),
    PaperFigure(6, "mu_i_vs_eta1_theta0", "compare", "mu(I) (grey) against constant eta = 1 Pa s (blue mesh)",
                {"reference": {}, "other": ETA1}, (0.18, 0.3, None)),
    PaperFigure(7, "mu_i_vs_eta0p1_theta0", "compare", "mu(I) (grey) against constant eta = 0.1 Pa s (blue mesh)",
                {"reference": {}, "other": dict(law="constant", eta=0.1)}, (0.18, 0.3, None)),
    PaperFigure(8, "mu_i_vs_eta10_theta0", "compare", "mu(I) (grey) against constant eta = 10 Pa s (blue mesh)",
                {"reference": {}, "other": dict(law="constant", eta=10.0)}, (0.18, 0.3, None), zoom=False),
    PaperFigure(9, "mu_i_speed_theta16", "fields", "mu(I), theta = 16 deg: the mass coloured by |u|",
                {"run": {"theta": 16.0}}, THETA16_TIMES, ("speed",)),
    PaperFigure(10, "mu_i_viscosity_theta16", "fields", "mu(I), theta = 16 deg: viscosity",
                {"run": {"theta": 16.0}}, THETA16_TIMES, ("viscosity",)),
    PaperFigure(11, "mu_i_strain_rate_pressure_theta16", "fields", "mu(I), theta = 16 deg: strain rate and pressure",
                {"run": {"theta": 16.0}}, (0.15, 0.23, 0.56), ("strain_rate_norm", "pressure")),
    PaperFigure(12, "mu_i_inertial_number_theta16", "fields", "mu(I), theta = 16 deg: I and mu(I)",
                {"run": {"theta": 16.0}}, (0.15, 0.23, 0.56), ("inertial_number", "friction_coefficient")),
    PaperFigure(13, "mu_i_vs_eta1_theta16", "compare", "mu(I) (grey) against eta = 1 Pa s (blue mesh)",
                {"reference": {"theta": 16.0}, "other": dict(ETA1, theta=16.0)}, (0.15, 0.3, 0.56, None)),
    PaperFigure(14, "gate_theta0", "compare", "eta = 1: with the gate (grey) and without (blue mesh)",
                {"reference": ETA1, "other": dict(ETA1, gate=False)}, (0.06, 0.12, 0.18, 0.3, None)),
    PaperFigure(15, "gate_theta16", "compare", "eta = 1: with the gate (grey) and without (blue mesh)",
                {"reference": dict(ETA1, theta=16.0), "other": dict(ETA1, theta=16.0, gate=False)},
                (0.06, 0.15, 0.3, None)),
    PaperFigure(16, "adherence_theta0", "compare", "eta = 1, no gate: bed friction mu_b (grey) against adherence "
                "(blue mesh)", {"reference": dict(ETA1, gate=False), "other": dict(ETA1, gate=False, bed="adherence")},
                (0.06, 0.18, 0.3, None)),
    PaperFigure(17, "high_bed_friction_theta0", "compare", "eta = 1, gate: mu_b = 0.48 (grey) against mu_b = 4.8 "
                "(blue mesh)", {"reference": ETA1, "other": dict(ETA1, mu_b=4.8)}, (0.06, 0.18, 0.3, None)),
    PaperFigure(18, "ux_profiles_theta0", "profiles", "eta = 1, theta = 0: u_x and its vertical profiles",
                {"run": ETA1}, (0.06, 0.18, 0.22, 0.3, 0.35), ("velocity_x",), xs=(0.10, 0.15, 0.30, 0.40)),
    PaperFigure(19, "uy_profiles_theta0", "profiles", "eta = 1, theta = 0: u_y and its vertical profiles",
                {"run": ETA1}, (0.06, 0.18, 0.3), ("velocity_y",), xs=(0.10, 0.15, 0.30)),
    PaperFigure(20, "yield_function_stress_theta0", "fields", "eta = 1, theta = 0: yield function F and ||sigma'||",
                {"run": ETA1}, (0.06, 0.18, 0.3, 0.42), ("yield_function", "stress_norm")),
    PaperFigure(21, "layers_theta0", "layers", "eta = 1, theta = 0: deformation of initially horizontal and "
                "vertical layers", {"run": ETA1}, (0.18, 0.3, None)),
]

BY_NAME = {f.name: f for f in FIGURES}

#: the study's own figures (paper_figures/<name>.png, beside the paper's): name -> caption in Snakemake's report
STUDY_FIGURES = {
    "deposits": "Final deposits: the free surface h(x) at the end of every run, one panel per slope angle (equal "
                "scales), with r_f and h_f listed",
    "verification_layers": "Verification: uniform layers (Drucker-Prager, mu(I), Bingham), the exact profile and "
                           "the numerical nodes",
    "speed_vs_error": "Speed against error: the errors of the runout r_f and of the deposit h(x) against wall time, "
                      "log-log, one row per case, one curve per sweep of one setting of the base run, the Pareto "
                      "front in grey",
    "hard_cases": "Hard cases: the final free surface of every case on the base mesh (dashed) and the refined one "
                  "(solid), its checks (mass, energy) in the panel title; red: a check fails",
    "peer_deposits": "Final deposits against an independent code (Basilisk, no-slip bed, free-slip wall, no gate): "
                     "h(x)/h0 of this model and of the peer's levels, one panel per law, the runouts A marked",
    "mesh_ladders": "Mesh ladders: per case, the differences between consecutive levels of each measured quantity "
                    "against h_min (log-log, relative to the finest value; e the deposit's L1 difference), and the "
                    "final surfaces of the ladder near the tip with the thicknesses of the runouts r(h > t)",
    "mesh_ladder_maps": "Where the flow dissipates on the mesh ladders: the density sigma':D of the internal "
                        "dissipation at the ladders' first stored time, one row per case, one panel per level "
                        "(coarse to fine), with the area that holds half of the dissipation",
    "well_posedness": "Where the runs are ill-posed: the share of the flowing kinetic energy in cells whose law "
                      "fails the Hadamard condition, against time, one curve per scenario, one panel per slope",
    "validation": "Validation against contact dynamics (Lagree, Staron & Popinet 2011) and Basilisk: per case, "
                  "h(x)/h0 at t = k T and the front x_f(t)/h0, this model on each of its meshes (dashed: the "
                  "coarser)",
}


def runs_of(figure: PaperFigure, scenarios) -> Optional[Dict[str, str]]:
    """``{role: scenario name}`` for a figure (the first match of each role), or None if one is missing."""
    out = {}
    for role, wanted in figure.roles.items():
        found = matching(scenarios, **wanted)
        if not found:
            return None
        out[role] = found[0].name
    return out


def draw(figure: PaperFigure, datasets: Dict[str, object], path: str, dpi=150):
    """Draw ``figure`` from ``{role: xarray dataset}`` into ``path``."""
    title = figure.title
    if figure.kind == "setup":
        from solver.io.archive import scenario_of
        plots.setup_figure([scenario_of(datasets[r]) for r in figure.roles], title, path, dpi)
    elif figure.kind == "fields":
        plots.fields_figure(datasets["run"], figure.fields, figure.times, title, path, dpi)
    elif figure.kind == "compare":
        plots.comparison_figure(datasets["reference"], datasets["other"], figure.times, title, path,
                                zoom=figure.zoom, dpi=dpi)
    elif figure.kind == "profiles":
        plots.profiles_figure(datasets["run"], figure.fields[0], figure.xs, figure.times, title, path, dpi)
    elif figure.kind == "layers":
        plots.layers_figure(datasets["run"], figure.times, title, path, dpi=dpi)
    else:
        raise ValueError(f"figure {figure.name}: unknown kind {figure.kind!r}")

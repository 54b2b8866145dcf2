"""Runs selected by their physics, not by their names: the figures, claims and tables follow the config;
the words that describe a run's physics."""
from __future__ import annotations

from solver.collapse.scenario import Scenario


#: Keys that change the physics of a run (the rest are numerics and output settings).
GEOMETRY_KEYS = ("r0", "h0", "theta")
BOUNDARY_KEYS = ("bed", "mu_b", "mu_w", "eta_f", "gate", "gate_speed")
RHEOLOGY_KEYS = {"constant": ("law", "mu_s", "eta", "kappa0"),
                 "mu_i": ("law", "mu_s", "mu_2", "I0", "k", "eta_min", "kappa0")}


def physics(scenario):
    """The settings that define the physical problem of a scenario (not the mesh, dt or solver)."""
    keys = GEOMETRY_KEYS + ("rho", "g") + BOUNDARY_KEYS + RHEOLOGY_KEYS[scenario.law]
    values = {key: getattr(scenario, key) for key in keys}
    if scenario.bed == "adherence":
        values.pop("mu_b")
    if not scenario.gate:
        values.pop("gate_speed")
    return values


def matching(scenarios, **wanted):
    """Scenarios (in config order) that are the paper's set-up except for ``wanted`` physics values.

    ``matching(s, law="constant", eta=1.0, gate=False)`` finds the paper's
    "no gate, eta = 1 Pa s" run whatever its name, mesh or time step.
    """
    reference = physics(Scenario(**wanted))
    return [scenario for scenario in scenarios.values() if physics(scenario) == reference]


def family(scenarios, vary, **wanted):
    """Scenarios equal to the paper's set-up with ``wanted`` except in the keys ``vary`` (in config order)."""
    def fixed(scenario):
        return {k: v for k, v in physics(scenario).items() if k not in vary and not (
            "law" in vary and k in RHEOLOGY_KEYS["constant"] + RHEOLOGY_KEYS["mu_i"])}
    reference = fixed(Scenario(**wanted))
    return [scenario for scenario in scenarios.values() if fixed(scenario) == reference]


def scenario_label(scenario):
    """Short description of a run: rheology, gate, bed condition, frictions."""
    law = "mu(I)" if scenario.law == "mu_i" else f"eta = {scenario.eta:g} Pa s"
    parts = [law, "gate" if scenario.gate else "no gate"]
    parts.append("adherence" if scenario.bed == "adherence" else f"mu_b = {scenario.mu_b:g}")
    parts.append(f"mu_w = {scenario.mu_w:g}")
    return ", ".join(parts)

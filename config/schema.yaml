$schema: "https://json-schema.org/draft/2020-12/schema"
title: Configuration of the granular-collapse study
description: >
  Scenarios of Ionescu, Mangeney, Bouchut & Roche (2015). Each scenario sets only
  what differs from `defaults`, which override the paper's values given here as
  `default` (the same values as solver.collapse.scenario.Scenario.defaults(); a test keeps them equal).
  SI units; angles in degrees. Rules that relate two keys (h_max >= h_min,
  mu_2 >= mu_s, snapshot times <= t_max, ...) are checked by solver.collapse.scenario
  when the Snakefile loads the config, before any job runs.
type: object
additionalProperties: false
# Only `scenarios` is required: every other section is optional, and the `default` of each of its
# settings here is the one the pipeline uses without it (workflow/rules/common.smk fills them in).
required: [scenarios]
properties:
  defaults:
    description: settings shared by every scenario
    $ref: "#/$defs/scenario"
  scenarios:
    description: named scenarios (each a mapping, `{}` for the defaults); a name becomes a folder results/<name>/
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/scenario_name"}
    additionalProperties: {$ref: "#/$defs/scenario"}
  figures:
    description: settings of the figures
    type: object
    additionalProperties: false
    properties:
      dpi: {type: integer, minimum: 50, maximum: 600, default: 150, description: "resolution of the PNG figures"}
  verification:
    description: settings of the uniform-layer verification (rule verification_layers)
    type: object
    additionalProperties: false
    properties:
      ny: {type: integer, minimum: 2, maximum: 512, default: 32, description: "cells across each layer"}
      increment_tol: {type: number, exclusiveMinimum: 0, maximum: 1.0e-2, default: 1.0e-7, description: "tolerance of the layers' ALG: every relative increment of the iterates below it (stopping: increments)"}
  benchmark:
    description: mesh of the ALG-core benchmark (rule benchmark_alg_core)
    type: object
    additionalProperties: false
    properties:
      nx: {type: integer, minimum: 1, maximum: 256, default: 17, description: "cells along the layer (about 10^4 degrees of freedom)"}
      ny: {type: integer, minimum: 1, maximum: 512, default: 34, description: "cells across the layer"}
  paper_only:
    description: "true: the paper's scenarios, figures and report only (no speed-against-error sweep, hard cases or validation; the report without their sections): `make paper`, or `snakemake -j2 --config paper_only=True` (Snakemake reads True and False as booleans)"
    type: boolean
    default: false
  checkpoint_every:
    description: "seconds of wall time between checkpoints of a simulation; a job interrupted (SIGKILL, lost machine) resumes from its last checkpoint when rerun"
    type: number
    minimum: 0
    default: 300
  speed_vs_error:
    description: "the speed-against-error sweep (study/speed_vs_error.py): cases x sweeps of levels (coarse to fine) over a base"
    type: object
    additionalProperties: false
    required: [cases, sweeps, reference]
    properties:
      cases: {description: "base scenarios of the sweep (scenario keys), by name", $ref: "#/$defs/sweep_cases"}
      base: {description: "settings shared by every run of the sweep", $ref: "#/$defs/scenario"}
      reference: {type: string, description: "the sweep whose finest (last) level is each case's reference (Richardson over its last three levels)"}
      sweeps: {$ref: "#/$defs/sweeps"}
  mesh_ladders:
    description: "mesh ladders (study/mesh_ladders.py): cases x sweeps of levels (coarse to fine) over a base, the shape of speed_vs_error; each case's ladder is its levels of the sweeps of `ladder`, in order, dividing h_min by one ratio at each of at least three levels; a case named like a scenario must be that scenario (its ladder gives the scenario's error bars)"
    type: object
    additionalProperties: false
    required: [cases, sweeps, ladder]
    properties:
      cases: {description: "base scenarios of the ladders (scenario keys), by name", $ref: "#/$defs/sweep_cases"}
      base: {description: "settings shared by every run of the ladders", $ref: "#/$defs/scenario"}
      ladder: {type: array, minItems: 1, uniqueItems: true, items: {type: string}, description: "the sweeps whose levels, in order, make each case's ladder"}
      # times (s) at which every run of the ladders stores its state (the scenario key's rule); the first is that
      # of the maps of the dissipation (study/dissipation_maps.py); on fixed steps they change no value of a run
      snapshot_times: {$ref: "#/$defs/scenario/properties/snapshot_times"}
      sweeps: {$ref: "#/$defs/sweeps"}
  hard_cases:
    description: "numerical stability on hard cases (study/hard_cases.py): each case on the base mesh and on the refined one"
    type: object
    additionalProperties: false
    required: [cases, refined]
    properties:
      cases:
        description: "scenario settings by case name; a case that sets h_min is run on its own mesh only"
        type: object
        minProperties: 1
        propertyNames: {$ref: "#/$defs/scenario_name"}
        additionalProperties: {$ref: "#/$defs/scenario"}
      base: {description: "settings shared by every hard-case run", $ref: "#/$defs/scenario"}
      refined: {description: "mesh settings of each case's refined run (h_min, h_max)", $ref: "#/$defs/scenario"}
  validation:
    description: "validation against independent references (study/validation.py): case name -> reference, scenario, meshes"
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/scenario_name"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [reference, length_unit, scenario, meshes]
      properties:
        reference: {type: string, description: "file of free-surface profiles h(x) at t = k T, k = 0, 1, ... (blocks separated by blank lines; x from the axis)"}
        length_unit: {$ref: "#/$defs/positive", description: "the reference file's unit of length, m"}
        peers: {type: string, description: "CSV of the front x_f / h0 of other codes at t = k T (column t_over_T, one per code)"}
        scenario: {description: "the case's scenario settings", $ref: "#/$defs/scenario"}
        meshes: {type: array, minItems: 1, items: {$ref: "#/$defs/scenario"}, description: "mesh settings (h_min, h_max) of each run, coarse to fine"}
  paper_scheme:
    description: "the paper's own numerical scheme on some of the paper's scenarios (study/paper_scheme.py): the report's column of the claims with it"
    type: object
    additionalProperties: false
    required: [settings, scenarios]
    properties:
      settings: {description: "the settings every run takes over its scenario's (numerics: paper, and any departure)", $ref: "#/$defs/scenario"}
      scenarios: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/scenario_name"}, description: "names of scenarios of the config"}
  peer_deposits:
    description: "final deposits against an independent code (study/peer_deposits.py): case name -> peer, reference, levels, laws"
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/scenario_name"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [peer, reference, length_unit, levels, laws, reference_law]
      properties:
        peer: {type: string, minLength: 1, maxLength: 200, description: "the other code and its case, in words (its first word names it in the figure)"}
        reference:
          type: string
          description: "path of the peer's deposit files with {law} and {level}: two columns x (from the upper wall) and h"
          pattern: "^[^{}]*[{]law[}][^{}]*[{]level[}][^{}]*$"
        length_unit: {$ref: "#/$defs/positive", description: "the peer files' unit of length, m"}
        levels: {type: array, minItems: 1, maxItems: 6, items: {type: integer, minimum: 0, maximum: 20}, description: "the peer's resolutions (its refinement levels), coarse to fine"}
        reference_law: {type: string, description: "the law the others' runouts are taken relative to (one of laws)"}
        base: {description: "scenario settings of every law's run (the peer's case: bed, wall, gate, bed length)", $ref: "#/$defs/scenario"}
        laws:
          type: object
          minProperties: 1
          propertyNames: {$ref: "#/$defs/scenario_name"}
          additionalProperties: {$ref: "#/$defs/scenario"}
          description: "law name (as in the peer's file names) -> its scenario settings"
$defs:
  sweep_cases:
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/scenario_name"}
    additionalProperties: {$ref: "#/$defs/scenario"}
  sweeps:
    description: "name -> list of levels (scenario keys), coarse to fine; or {cases: [names], levels: [...]} to run a sweep for some cases only (study/sweeps.py)"
    type: object
    minProperties: 1
    additionalProperties:
      oneOf:
        - {type: array, minItems: 1, items: {$ref: "#/$defs/sweep_level"}}
        - type: object
          additionalProperties: false
          required: [cases, levels]
          properties:
            cases: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/scenario_name"}}
            levels: {type: array, minItems: 1, items: {$ref: "#/$defs/sweep_level"}}
  sweep_level:
    description: "one level of a sweep: its settings (scenario keys), or {cases: [names], settings: {...}} to run it for some of the sweep's cases only"
    oneOf:
      - {$ref: "#/$defs/scenario"}
      - type: object
        additionalProperties: false
        required: [cases, settings]
        properties:
          cases: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/scenario_name"}}
          settings: {$ref: "#/$defs/scenario"}
  # a pattern is matched against the whole string (ECMA-262's `$`; solver.collapse.config checks with re.fullmatch,
  # since Python's `$` also matches before a trailing newline): keep every pattern anchored ^...$
  positive: {type: number, exclusiveMinimum: 0}
  scenario_name:
    description: "a scenario's name in a config: a letter, then letters, digits or _ (it becomes a folder results/<name>/)"
    type: string
    pattern: "^[A-Za-z][A-Za-z0-9_]*$"
  run_name:
    description: "the name of a run the pipeline hands to a script (--scenario-json): a scenario name, or one the study derives from a config entry, which may also hold - (speed-against-error runs: eta1_theta0_h6p6mm-20mm_dt1ms_it60)"
    type: string
    pattern: "^[A-Za-z][A-Za-z0-9_-]*$"
  scenario:
    type: object
    additionalProperties: false
    properties:
      # geometry
      r0: {type: number, exclusiveMinimum: 0, maximum: 100, default: 0.2, description: "column length along the bed, m"}
      h0: {type: number, exclusiveMinimum: 0, maximum: 100, default: 0.14, description: "column height, m"}
      theta: {type: number, minimum: 0, exclusiveMaximum: 90, default: 0.0, description: "bed inclination, degrees"}
      bed_length: {type: number, exclusiveMinimum: 0, maximum: 1000, default: 1.0, description: "length of the simulated bed from the upper wall, m"}
      # material (Table 1)
      law: {enum: [constant, mu_i], default: mu_i, description: "viscosity law: constant eta (eq. 18) or mu(I) (eq. 14)"}
      mu_s: {type: number, minimum: 0, maximum: 5, default: 0.48, description: "static friction coefficient of the yield limit (9)"}
      mu_2: {type: number, minimum: 0, maximum: 5, default: 0.73, description: "limiting friction coefficient of mu(I) (11)"}
      I0: {type: number, exclusiveMinimum: 0, maximum: 10, default: 0.279, description: "I_0 of mu(I) (11)"}
      k: {type: number, exclusiveMinimum: 0, maximum: 10, default: 0.035, description: "d sqrt(rho_s), kg^1/2 m^-1/2"}
      eta: {type: number, exclusiveMinimum: 0, maximum: 1.0e+4, default: 1.0, description: "constant viscosity, Pa s"}
      eta_min: {type: number, exclusiveMinimum: 0, maximum: 1.0e+4, default: 0.1, description: "viscosity floor of mu(I), Pa s"}
      viscosity_floor: {enum: [rate, total], default: rate, description: "what eta_min floors (mu_i): the rate-dependent viscosity, the yield stress added (the paper's), or the total effective viscosity mu(I) p / (2 ||D||) (Lagree et al. 2011)"}
      kappa0: {type: number, minimum: 0, maximum: 1.0e+6, default: 0.0, description: "cohesion, Pa"}
      rho: {type: number, exclusiveMinimum: 0, maximum: 2.0e+4, default: 1550.0, description: "bulk density, kg m-3"}
      g: {type: number, exclusiveMinimum: 0, maximum: 100, default: 9.81, description: "gravity, m s-2"}
      # boundaries
      bed: {enum: [coulomb, adherence], default: coulomb, description: "bed condition: Coulomb friction mu_b or no slip"}
      mu_b: {type: number, minimum: 0, maximum: 100, default: 0.48, description: "bed friction coefficient (20)"}
      mu_w: {type: number, minimum: 0, maximum: 100, default: 0.18, description: "upper-wall friction coefficient (20)"}
      eta_f: {type: number, exclusiveMinimum: 0, maximum: 1.0e+4, default: 0.1, description: "regularising friction viscosity of (20), Pa s m-1"}
      gate: {type: boolean, default: true, description: "release by a gate lifted at gate_speed (else instantaneous)"}
      gate_speed: {type: number, exclusiveMinimum: 0, maximum: 1000, default: 2.3, description: "gate lifting speed V_b, m s-1"}
      # mesh
      h_min: {type: number, exclusiveMinimum: 0, maximum: 10, default: 0.0033, description: "smallest edge length, m"}
      h_max: {type: number, exclusiveMinimum: 0, maximum: 10, default: 0.01, description: "largest edge length, m"}
      remesh_every: {type: integer, minimum: 0, default: 25, description: "remesh every this many steps (0: only on quality)"}
      remesh_quality: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.25, description: "remesh when a triangle's shape quality falls below"}
      size_pressure: {type: ["number", "null"], exclusiveMinimum: 0, default: null, description: "p_ref of the mesh size field, Pa (null: rho g h0 cos(theta) / 2)"}
      size_speed: {type: number, exclusiveMinimum: 0, default: 0.2, description: "u_ref of the mesh size field, m s-1"}
      # time
      dt: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.001, description: "time step (the smallest one with dt_control courant), s"}
      dt_control: {type: string, enum: [fixed, courant], default: courant, description: "steps of 2^j dt <= dt_max with 2^j dt U <= courant h_min (U: max |u| of the last step, at least the gate speed while it is down), or a fixed dt (the paper)"}
      courant: {type: number, exclusiveMinimum: 0, maximum: 100, default: 0.25, description: "Courant number of dt_control courant"}
      dt_max: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.004, description: "largest step of dt_control courant, s"}
      t_max: {type: number, exclusiveMinimum: 0, maximum: 1000, default: 2.0, description: "end time if not at rest before, s"}
      snapshot_times:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        maxItems: 200
        default: [0.06, 0.18, 0.3, 0.5, 0.76]
        description: "times of the stored states (the final state is always stored), s"
      front_stop_speed: {type: number, exclusiveMinimum: 0, default: 0.01, description: "front speed below which the front counts as stopped (t_f), m s-1"}
      rest_speed: {type: number, exclusiveMinimum: 0, default: 0.005, description: "the run ends when max |u| falls below, m s-1"}
      # augmented Lagrangian
      r: {type: number, exclusiveMinimum: 0, default: 100.0, description: "augmentation parameter, Pa s"}
      residual_tol: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.01, description: "tolerance of stopping: residuals (dimensionless): every residual force per unit mass below residual_tol g, every compatibility gap below residual_tol U (m/s; U = sqrt(g h0)); unused by stopping: increments"}
      increment_tol: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.001, description: "tolerance of stopping: increments (dimensionless): every relative L2 increment of the iterates below increment_tol (the paper's rule; its value is ours); unused by stopping: residuals"}
      max_iterations: {type: integer, minimum: 1, default: 1000, description: "ALG iterations per step at most"}
      min_iterations: {type: integer, minimum: 1, default: 1, description: "ALG iterations per step at least (the paper's increments need about 60: docs/numerics.md)"}
      pressure_relaxation: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.3, description: "relaxation of the pressure in kappa(p)"}
      accelerator: {type: string, enum: [none, nesterov], default: nesterov, description: "nonlinear solver: the paper's ALG2 (none), or ALG2 with Nesterov's extrapolation of the multipliers and adaptive restart (nesterov)"}
      factorisation: {type: string, enum: [ldlt, lu], default: ldlt, description: "factorisation of the step-1 operator: MUMPS LDL^T of the symmetric matrix, or LU (the same solution to round-off)"}
      multiplier_points: {type: string, enum: [gauss, vertices], default: gauss, description: "where sigma', gamma and the local step live: the 3 points of the degree-2 rule (one discrete augmented Lagrangian; a resting mass stays at rest) or the paper's vertices"}
      stopping: {type: string, enum: [increments, residuals], default: residuals, description: "stopping rule of a step's ALG: the paper's relative increments (with min_iterations), or the optimality residuals node by node (forces per unit mass below residual_tol g, gaps below residual_tol U)"}
      augmentation: {type: string, enum: [uniform, local], default: local, description: "augmentation parameter: r everywhere (the paper's), or set node by node from the viscosity, the cell height and dt (constant on each cell)"}
      numerics: {type: string, enum: [default, paper], default: default, description: "preset of the numerics (solver/collapse/presets.py): this project's (default), or the paper's scheme (paper: vertex multipliers, increments stopping with at least 60 iterations, uniform r = 100 Pa s, r_f = r / h_b, plain ALG2, fixed 1 ms steps); it gives the values of the keys it sets that the entry does not set itself"}
      step_solver: {type: string, enum: [alg, newton], default: alg, description: "step solver: the paper's augmented Lagrangian iteration (alg), or the semismooth Newton augmented Lagrangian method (newton: the same discrete problem; needs multiplier_points gauss and stopping residuals)"}
      friction_augmentation: {type: string, enum: [volume, spectral], default: spectral, description: "default r_f of the Coulomb parts: r / h_b (the paper's, weighs like the volume term; r_c / h_c cell by cell with the local augmentation), or the geometric mean of the extreme curvatures of the slip sub-problem from the facet length and the depth of material (spectral)"}

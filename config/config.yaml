# The study of Ionescu, Mangeney, Bouchut & Roche (2015): every scenario of the paper.
# Validated against config/schema.yaml (units, ranges, defaults) before any job runs.
# A scenario sets only what differs from `defaults`, which override the paper's values
# (Table 1, Section 3: h_min 3.3 mm, h_max 1 cm, dt 1 ms, gate at 2.3 m/s, mu_b 0.48,
# mu_w 0.18, mu(I) with eta_min 0.1 Pa s, theta 0). Results: results/<name>/collapse.nc.
# To add a scenario, add an entry here; `snakemake -j2` runs only what is new or changed.

defaults: {}

scenarios:
  # Section 3.1, Figures 2-8: theta = 0 with the gate, mu(I) against constant eta
  mu_i_theta0: &mu_i_theta0
    law: mu_i
    snapshot_times: &times_theta0 [0.06, 0.12, 0.18, 0.22, 0.3, 0.35, 0.42, 0.5, 0.76, 1.02]
  eta1_theta0: &eta1_theta0
    law: constant
    eta: 1.0
    snapshot_times: *times_theta0
  eta0p1_theta0: &eta0p1_theta0
    law: constant
    eta: 0.1
    snapshot_times: *times_theta0
  eta10_theta0: &eta10_theta0
    law: constant
    eta: 10.0
    snapshot_times: *times_theta0

  # Section 3.2, Figures 9-13: theta = 16 deg (the front passes 0.9 m: bed of 2 m)
  mu_i_theta16: &mu_i_theta16
    law: mu_i
    theta: 16.0
    bed_length: 2.0
    t_max: 2.5
    snapshot_times: &times_theta16 [0.06, 0.15, 0.23, 0.3, 0.4, 0.56, 0.8, 1.0, 1.3]
  eta1_theta16: &eta1_theta16
    law: constant
    eta: 1.0
    theta: 16.0
    bed_length: 2.0
    t_max: 2.5
    snapshot_times: *times_theta16

  # Section 4.1, Figures 14-15: instantaneous release (no gate), eta = 1
  eta1_theta0_nogate: &eta1_theta0_nogate
    law: constant
    eta: 1.0
    gate: false
    snapshot_times: *times_theta0
  eta1_theta16_nogate: &eta1_theta16_nogate
    law: constant
    eta: 1.0
    theta: 16.0
    bed_length: 2.0
    t_max: 2.5
    gate: false
    snapshot_times: *times_theta16

  # Section 4.2, Figure 16: adherence (no slip) at the bed, no gate (compare eta1_theta0_nogate)
  eta1_theta0_nogate_adherence: &eta1_theta0_nogate_adherence
    law: constant
    eta: 1.0
    gate: false
    bed: adherence
    snapshot_times: *times_theta0
  # Figure 17: very high bed friction, with the gate (compare eta1_theta0)
  eta1_theta0_mub4p8: &eta1_theta0_mub4p8
    law: constant
    eta: 1.0
    mu_b: 4.8
    snapshot_times: *times_theta0
  # Section 4.2: wall friction tan 25.5 deg instead of tan 10.5 deg (compare eta1_theta0)
  eta1_theta0_wall25p5: &eta1_theta0_wall25p5
    law: constant
    eta: 1.0
    mu_w: 0.477
    snapshot_times: *times_theta0

# Validation against an independent reference (study/validation.py; `snakemake -j2 validation`): each case
# on each of its meshes against the reference's free-surface profiles at t = k T (T = sqrt(h0/g)).
# Lagree, Staron & Popinet (J. Fluid Mech. 686, 2011): aspect ratio 1.42 on a no-slip bed against the
# symmetry axis (mu_w 0), no gate, their mu(I) (mu_s 0.32, mu_2 0.60, I0 0.4, k = d sqrt(rho), d = 5 mm)
# and viscosity floor rho d sqrt(g d) = 1.71 Pa s; the reference is Staron's contact dynamics.
validation:
  lagree2011_a142:
    reference: &lagree_cd config/reference/lagree2011/staron_cd_a1.42.dat
    length_unit: 0.005      # the file's x and h are in grain diameters d (m)
    peers: &lagree_peers config/reference/lagree2011/basilisk_fronts.csv
    scenario: &lagree {law: mu_i, h0: 0.324, r0: 0.2282, mu_s: 0.32, mu_2: 0.60, I0: 0.4, k: 0.196, eta_min: 1.71,
                       bed: adherence, mu_w: 0.0, gate: false, bed_length: 1.5, dt: 5.0e-4, dt_control: courant,
                       t_max: 1.277}
    meshes: &lagree_meshes
      - {h_min: 0.01, h_max: 0.02}
      - {h_min: 0.0065, h_max: 0.013}
  # the same with Lagree et al.'s floor: the total effective viscosity mu(I) p / (2 ||D||) floored at eta_min
  lagree2011_a142_total_floor:
    reference: *lagree_cd
    length_unit: 0.005
    peers: *lagree_peers
    scenario: {<<: *lagree, viscosity_floor: total}
    meshes: *lagree_meshes

# The paper's own numerical scheme (study/paper_scheme.py; `snakemake -j2 paper_figures/REPORT.md`): the
# scenarios of the claims at theta = 0 run again with numerics: paper (solver/collapse/presets.py), for the
# report's column "the paper's scheme" and the classification of the failing claims. One departure: the yield
# limit at a relaxed pressure (omega = 0.3, the same fixed point): with the pressure itself (omega = 1) the
# iteration does not reach increments of 1e-3 on the paper's mesh by step 2 (mu(I) and eta = 1).
paper_scheme:
  settings: {numerics: paper, pressure_relaxation: 0.3}
  scenarios: [mu_i_theta0, eta1_theta0, eta0p1_theta0, eta10_theta0, eta1_theta0_nogate,
              eta1_theta0_nogate_adherence, eta1_theta0_mub4p8]

# Final deposits against an independent code (study/peer_deposits.py; `snakemake -j2 peer_deposits`): the
# paper's column as Basilisk ran it (config/reference/basilisk_noslip/README.md: no-slip bed, free-slip wall,
# no gate, a domain 4 h0 long), one run per law on the paper's mesh, against the peer's levels 7 and 8.
peer_deposits:
  basilisk_noslip:
    peer: Basilisk (granular.h of Lagrée, Staron & Popinet 2011), no-slip bed, free-slip wall, no gate
    reference: config/reference/basilisk_noslip/{law}_level{level}.dat
    length_unit: 0.14       # the files' x and h are in units of h0 (m)
    levels: [7, 8]          # cells of 4.4 and 2.2 mm
    reference_law: mui
    base: {bed: adherence, mu_w: 0.0, gate: false, bed_length: 0.56, t_max: 2.0}
    laws:
      mui: {law: mu_i}
      eta0p1: {law: constant, eta: 0.1}
      eta1: {law: constant, eta: 1.0}
      eta10: {law: constant, eta: 10.0}

figures:
  dpi: 150

verification:
  ny: 32          # cells across each uniform layer
  increment_tol: 1.0e-7     # the layers' ALG: relative increments below it
benchmark:
  nx: 17          # about 10^4 degrees of freedom
  ny: 34

# Speed against error (study/speed_vs_error.py; `snakemake -j2 speed_vs_error`): each sweep changes
# one setting of the base run, levels coarse to fine. Each case is a case of the mesh ladders below (the
# same alias): its errors are against the limit of its ladder, on the first quantity that converges there
# (else against the finest level of the `reference` sweep, the paper's mesh at a tolerance ten times
# tighter than the default, as before the ladders). A sweep that divides one setting (h_min, dt, courant or residual_tol) by a fixed
# ratio gets an observed order of convergence from its last three levels (Richardson); the base run
# is the default numerics (Courant steps, C = 0.25) on a mesh twice the paper's, at residual_tol 1e-3.
speed_vs_error:
  cases:
    eta1_theta0: *eta1_theta0
    mu_i_theta0: *mu_i_theta0
  base: {h_min: 0.0066, h_max: 0.02, residual_tol: 0.001, t_max: 1.5, bed_length: 2.0}
  reference: mesh
  sweeps:
    mesh:
      - {h_min: 0.0132, h_max: 0.04}
      - {h_min: 0.0066, h_max: 0.02}
      - {h_min: 0.0033, h_max: 0.01}
    # the paper's fixed steps
    time_step:
      - {dt_control: fixed, dt: 0.004}
      - {dt_control: fixed, dt: 0.002}
      - {dt_control: fixed, dt: 0.001}
    # steps of 1, 2 or 4 ms from the Courant number U dt / h_min (solver/collapse/simulation.py)
    # (no observed order: below C = 0.25 most steps are the smallest, dt = 1 ms)
    courant:
      - {courant: 0.5}
      - {courant: 0.25}
    # the residual bound of every ALG step (forces per unit mass in units of g, gaps)
    tolerance:
      - {residual_tol: 0.1}
      - {residual_tol: 0.01}
      - {residual_tol: 0.001}
    # the study's default numerics on the paper's mesh (h 3.3 mm - 1 cm, residual_tol 1e-2): the paper set's settings
    paper_mesh_default:
      - {h_min: 0.0033, h_max: 0.01, residual_tol: 0.01}


# Mesh ladders (study/mesh_ladders.py; `snakemake -j2 mesh_ladders`; issue 32): which quantities of the
# deposit converge under refinement, with observed orders and Richardson estimates, and each paper
# scenario's error bars (a case named like a scenario is that scenario: the aliases). The shape of the
# speed_vs_error section; a sweep may be limited to some cases. The ladder (the sweeps of `ladder`, their
# levels in order) refines the time step with the mesh (dt = h_min x 1 ms / 3.3 mm, fixed steps: the
# Courant number held), so neither error is held fixed; the four laws at 0 deg go one level further. The
# other sweeps separate the candidate causes at the three coarse levels: the time step (half the ladder's),
# the tolerance (ten times tighter) and remeshing (every 0.1 s at every level, where the default remeshes
# every 25 steps: at 13.2 mm, with 4 ms steps, that is the ladder's own run, so this sweep changes the
# two finer levels; or at a stricter triangle quality, 0.4 where the default is 0.25). h_max = 3 h_min,
# as the hard cases.
mesh_ladders:
  cases:
    mu_i_theta0: *mu_i_theta0
    eta1_theta0: *eta1_theta0
    eta0p1_theta0: *eta0p1_theta0
    eta10_theta0: *eta10_theta0
    mu_i_theta16: *mu_i_theta16
    eta1_theta16: *eta1_theta16
    eta1_theta0_nogate: *eta1_theta0_nogate
    eta1_theta16_nogate: *eta1_theta16_nogate
    eta1_theta0_nogate_adherence: *eta1_theta0_nogate_adherence
    eta1_theta0_mub4p8: *eta1_theta0_mub4p8
    eta1_theta0_wall25p5: *eta1_theta0_wall25p5
    # not a paper scenario: mu(I) released without the gate, the gate's part in mu(I)'s ladder (a cause)
    mu_i_theta0_nogate: {<<: *mu_i_theta0, gate: false}
    # not a paper scenario: eta = 10 declared at rest at 1 mm/s instead of 5 mm/s (how far its deposit creeps)
    eta10_theta0_rest1mm: {<<: *eta10_theta0, rest_speed: 0.001}
  base: {dt_control: fixed, t_max: 2.5, bed_length: 2.0}
  ladder: [mesh_and_step, finest]
  # the states stored by every run: the failing column (0.1 s), where the levels part (0.3 s)
  snapshot_times: [0.1, 0.3]
  sweeps:
    mesh_and_step:
      - {h_min: 0.0132, h_max: 0.0396, dt: 0.004}
      - {h_min: 0.0066, h_max: 0.0198, dt: 0.002}
      - {h_min: 0.0033, h_max: 0.0099, dt: 0.001}
    finest:
      cases: [mu_i_theta0, eta1_theta0, eta0p1_theta0, eta10_theta0, mu_i_theta0_nogate]
      levels:
        - {h_min: 0.00165, h_max: 0.00495, dt: 0.0005}
    half_step:
      cases: &laws [mu_i_theta0, eta1_theta0, eta0p1_theta0, eta10_theta0]
      levels:
        - {h_min: 0.0132, h_max: 0.0396, dt: 0.002}
        - {h_min: 0.0066, h_max: 0.0198, dt: 0.001}
        - {h_min: 0.0033, h_max: 0.0099, dt: 0.0005}
    # at 3.3 mm with 1 ms steps the ALG does not reach residual_tol 1e-3 in 1 000 iterations within the first
    # steps for the three constant viscosities (step 1 for eta = 10, 2 for eta = 1, 5 for eta = 0.1; measured
    # 2026-12-21): that level is run for mu(I) alone
    tight_tolerance:
      cases: *laws
      levels:
        - {h_min: 0.0132, h_max: 0.0396, dt: 0.004, residual_tol: 0.001}
        - {h_min: 0.0066, h_max: 0.0198, dt: 0.002, residual_tol: 0.001}
        - cases: [mu_i_theta0]
          settings: {h_min: 0.0033, h_max: 0.0099, dt: 0.001, residual_tol: 0.001}
    # the ladder remeshing every 0.1 s at every level (the default, every 25 steps, remeshes twice as often in
    # time at each finer level of a ladder that halves dt); its 1.65 mm level for the two laws of the paper's case
    remesh_in_time:
      cases: *laws
      levels:
        - {h_min: 0.0132, h_max: 0.0396, dt: 0.004, remesh_every: 25}
        - {h_min: 0.0066, h_max: 0.0198, dt: 0.002, remesh_every: 50}
        - {h_min: 0.0033, h_max: 0.0099, dt: 0.001, remesh_every: 100}
        - cases: [mu_i_theta0, eta1_theta0]
          settings: {h_min: 0.00165, h_max: 0.00495, dt: 0.0005, remesh_every: 200}
    strict_remesh_quality:
      cases: *laws
      levels:
        - {h_min: 0.0132, h_max: 0.0396, dt: 0.004, remesh_quality: 0.4}
        - {h_min: 0.0066, h_max: 0.0198, dt: 0.002, remesh_quality: 0.4}
        - {h_min: 0.0033, h_max: 0.0099, dt: 0.001, remesh_quality: 0.4}

# Numerical stability on hard cases (study/hard_cases.py; `snakemake -j2 hard_cases`): every case
# on the base mesh (1.32-4 cm) and on the refined one (6.6 mm-2 cm), the default numerics (steps of 1-4 ms);
# a case that sets its own mesh runs once. Checks: ended at rest or t_max, no NaN/inf, mass within
# 0.8 %, kinetic energy below the potential energy released; the change under refinement is reported.
hard_cases:
  base: {h_min: 0.0132, h_max: 0.04, dt: 0.001, t_max: 1.5, bed_length: 2.0}
  refined: {h_min: 0.0066, h_max: 0.02}
  cases:
    eta0p1: {law: constant, eta: 0.1}
    eta0p05: {law: constant, eta: 0.05}
    mu_i: {law: mu_i}
    mu_i_eta_min0p05: {law: mu_i, eta_min: 0.05}
    mu_b4p8: {law: mu_i, mu_b: 4.8}
    adherence: {law: mu_i, bed: adherence}
    # the first second of the flow down slopes near the friction angle (atan 0.48 = 25.6 deg)
    theta22: {law: mu_i, theta: 22.0, bed_length: 3.0, t_max: 1.0}
    theta25: {law: mu_i, theta: 25.0, bed_length: 3.0, t_max: 1.0}
    tall_a2: {law: mu_i, r0: 0.1, h0: 0.2}
    tall_a4: {law: mu_i, r0: 0.07, h0: 0.28}
    no_gate: {law: mu_i, gate: false}
    dt2ms: {law: mu_i, dt: 0.002}
    # the mesh ladder of mu_i (with mu_i and mu_i_refined): 2.64 cm and the paper's 3.3 mm
    coarse_mesh: {law: mu_i, h_min: 0.0264, h_max: 0.08}
    fine_mesh: {law: mu_i, h_min: 0.0033, h_max: 0.01}
